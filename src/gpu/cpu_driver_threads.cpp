// Finds a CPU driver's compute workers by their run time during a busy dispatch, then spreads them over the
// allowed CPUs (see cpu_driver_threads.h).
#include "esam/gpu/cpu_driver_threads.h"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <map>

#include "esam/gpu/arena.h"
#include "esam/gpu/context.h"
#include "esam/gpu/recorder.h"

#ifdef __linux__
#include <dirent.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

namespace esam::gpu {

#ifdef __linux__
namespace {

// Nanoseconds each thread of this process has run (/proc/self/task/<tid>/schedstat, first field); empty when
// the kernel does not report it.
std::map<int, uint64_t> thread_run_ns() {
  std::map<int, uint64_t> out;
  for (int tid : process_threads()) {
    std::ifstream f("/proc/self/task/" + std::to_string(tid) + "/schedstat");
    uint64_t ns = 0;
    if (f >> ns) out[tid] = ns;
  }
  return out;
}

}  // namespace

std::vector<int> process_threads() {
  std::vector<int> out;
  DIR* dir = opendir("/proc/self/task");
  if (!dir) return out;
  while (const dirent* e = readdir(dir))
    if (const int tid = std::atoi(e->d_name); tid > 0) out.push_back(tid);
  closedir(dir);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> thread_cpus(int tid) {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(tid, sizeof(set), &set) != 0) return cpus;
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &set)) cpus.push_back(c);
  return cpus;
}

DriverThreadPinning pin_cpu_driver_workers(Context& ctx, const std::vector<int>& created) {
  DriverThreadPinning r;
  const int self = int(syscall(SYS_gettid));
  const std::vector<int> cpus = thread_cpus(0);
  if (cpus.size() < 2) {
    r.note = "fewer than 2 CPUs allowed";
    return r;
  }
  // 16 short workgroups per CPU in one dispatch, so that every worker runs some.
  const uint32_t groups = uint32_t(16 * cpus.size()), iterations = 20000;
  Arena arena(ctx, "driver thread calibration", MemoryKind::device, 1 << 16);
  const Tensor out = arena.tensor(DType::f32, {int64_t(groups) * 8});
  Recorder rec(ctx, 1 << 16);
  Pipeline& spin = ctx.pipeline("cpu_spin");
  rec.dispatch(spin, {gpu::out(out)}, iterations, 1, 1, 1, "cpu_spin");  // carries the JIT
  rec.run();
  const auto start = thread_run_ns();
  if (start.empty()) {
    r.note = "/proc/self/task/*/schedstat is not available";
    return r;
  }
  // Workers share the dispatches' run time; the driver's queue thread only hands them over and waits (with no
  // workers, LP_NUM_THREADS=0, it runs them itself: one thread, nothing pinned). A worker that woke late may
  // get little of one dispatch, so there are two or more, and a thread counts with 5 % of the total.
  for (int round = 0; round < 4 && (round < 2 || r.workers.size() < 2); ++round) {
    rec.dispatch(spin, {gpu::out(out)}, iterations, groups, 1, 1, "cpu_spin");
    rec.run();
    const auto now = thread_run_ns();
    std::vector<std::pair<int, uint64_t>> ran;  // (tid, ns) of the driver's threads
    uint64_t total = 0;
    for (const auto& [tid, ns] : now) {
      const auto b = start.find(tid);
      if (tid == self || b == start.end() || ns < b->second ||
          std::find(created.begin(), created.end(), tid) == created.end())
        continue;
      ran.push_back({tid, ns - b->second});
      total += ns - b->second;
    }
    r.workers.clear();
    for (const auto& [tid, ns] : ran)
      if (total > 0 && ns * 20 >= total) r.workers.push_back(tid);
  }
  if (r.workers.size() < 2) {
    r.note = std::to_string(r.workers.size()) + " driver thread(s) ran the calibration dispatches";
    r.workers.clear();
    return r;
  }
  for (size_t i = 0; i < r.workers.size(); ++i) {
    const int cpu = cpus[i % cpus.size()];
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(r.workers[i], sizeof(set), &set) != 0) {
      // Leave the workers as they were rather than half pinned.
      cpu_set_t all;
      CPU_ZERO(&all);
      for (int c : cpus) CPU_SET(c, &all);
      for (size_t j = 0; j < i; ++j) sched_setaffinity(r.workers[j], sizeof(all), &all);
      r.cpus.clear();
      r.note = "sched_setaffinity refused";
      return r;
    }
    r.cpus.push_back(cpu);
  }
  return r;
}

#else

std::vector<int> thread_cpus(int) { return {}; }

std::vector<int> process_threads() { return {}; }

DriverThreadPinning pin_cpu_driver_workers(Context&, const std::vector<int>&) {
  DriverThreadPinning r;
  r.note = "thread pinning is implemented for Linux only";
  return r;
}

#endif

}  // namespace esam::gpu
