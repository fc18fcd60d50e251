#pragma once
// CPU drivers (lavapipe) run each dispatch's workgroups on a pool of worker threads, one per CPU, that sleep
// between dispatches. Linux often wakes two of them on the same CPU (the waker's), and for dispatches of a
// few hundred microseconds they then share it until the end, so short dispatches' times vary from run to
// run. Pinning the workers to distinct CPUs removes the slow mode (ContextOptions::pin_cpu_driver_threads,
// off by default). The driver does not name its workers, so they are found by what they do: the threads of
// this process that the driver created with the device and that ran during a calibration dispatch of many
// workgroups (the driver's queue thread only hands work over and waits).
#include <string>
#include <vector>

namespace esam::gpu {

class Context;

struct DriverThreadPinning {
  std::vector<int> workers;  // thread ids found running the calibration dispatch (ascending)
  std::vector<int> cpus;     // the CPU each was pinned to (empty when nothing was pinned)
  std::string note;          // why nothing was pinned, or "" when it was
};

// Linux only (elsewhere: nothing pinned, with a note). `created` are the threads that appeared while the
// device was created (process_threads() before and after). Pins only when at least two of them ran the
// calibration and two CPUs are allowed; never touches the calling thread. Costs one small pipeline and a
// short calibration dispatch.
DriverThreadPinning pin_cpu_driver_workers(Context& ctx, const std::vector<int>& created);

// The thread ids of this process, ascending (Linux; empty elsewhere).
std::vector<int> process_threads();

// The CPUs a thread may run on (Linux; empty elsewhere or on error).
std::vector<int> thread_cpus(int tid);

}  // namespace esam::gpu
