// esam bench sort: keys/s of the stable radix sort (32-bit keys + 32-bit payload) vs std::stable_sort.
#include <chrono>
#include <cstdio>
#include <random>

#include "baseline/cpu_baseline.h"
#include "cli/bench_cases.h"
#include "esam/ops/sort.h"

namespace esam::cli {

nlohmann::json bench_sort(gpu::Context& ctx, const BenchOptions& o) {
  const size_t n = o.quick ? 10000 : 1000000;
  gpu::Arena arena(ctx, "bench", gpu::MemoryKind::device, 64u << 20);
  auto keys = arena.tensor(gpu::DType::u32, {int64_t(n)});
  auto vals = arena.tensor(gpu::DType::u32, {int64_t(n)});
  auto keys_out = arena.tensor(gpu::DType::u32, {int64_t(n)});
  auto vals_out = arena.tensor(gpu::DType::u32, {int64_t(n)});
  std::mt19937 rng(1);
  std::vector<uint32_t> k(n), v(n);
  for (size_t i = 0; i < n; ++i) k[i] = uint32_t(rng()), v[i] = uint32_t(i);
  ctx.upload(keys, k.data(), n * 4);
  ctx.upload(vals, v.data(), n * 4);
  gpu::Recorder rec(ctx);
  rec.set_timing(true);
  ops::radix_sort_u32(rec, keys, vals, keys_out, vals_out);  // warm-up (JIT)
  rec.run();
  double best_wall = 1e30, best_gpu = 1e30;
  for (int r = 0; r < o.reps; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    ops::radix_sort_u32(rec, keys, vals, keys_out, vals_out);
    rec.run();
    best_wall = std::min(best_wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    double gpu_us = 0;
    for (auto& t : rec.timings()) gpu_us += t.gpu_us;
    best_gpu = std::min(best_gpu, gpu_us * 1e-6);
  }
  const double cpu = baseline::stable_sort_seconds(n, o.reps);
  const double gpu_rate = double(n) / best_wall, gpu_kernel_rate = double(n) / best_gpu, cpu_rate = double(n) / cpu;
  std::printf("\nsort %zu (u32 key, u32 payload), stable   %12s %14s %8s\n", n, "Mkeys/s", "stable_sort", "ratio");
  std::printf("  radix sort, wall (record+submit+wait)     %12.1f %14.1f %8.3f\n", gpu_rate * 1e-6, cpu_rate * 1e-6,
              gpu_rate / cpu_rate);
  std::printf("  radix sort, GPU time of its dispatches    %12.1f %14.1f %8.3f\n", gpu_kernel_rate * 1e-6,
              cpu_rate * 1e-6, gpu_kernel_rate / cpu_rate);
  return {{"n", n},
          {"mkeys_per_s", gpu_rate * 1e-6},
          {"mkeys_per_s_gpu_time", gpu_kernel_rate * 1e-6},
          {"stable_sort_mkeys_per_s", cpu_rate * 1e-6},
          {"ratio", gpu_rate / cpu_rate}};
}

}  // namespace esam::cli
