// esam bench copy / dispatch: memory bandwidth of the texel-read copy kernel and of vkCmdCopyBuffer
// against host memcpy, and the cost of one dispatch.
#include <chrono>
#include <cstdio>

#include "baseline/cpu_baseline.h"
#include "cli/bench_cases.h"
#include "esam/gpu/recorder.h"

namespace esam::cli {

nlohmann::json bench_copy(gpu::Context& ctx, const BenchOptions& o) {
  const size_t bytes = o.quick ? (4u << 20) : (64u << 20);
  gpu::Arena arena(ctx, "bench", gpu::MemoryKind::device, 2 * bytes + (1u << 20));
  auto src = arena.tensor(gpu::DType::u32, {int64_t(bytes / 4)});
  auto dst = arena.tensor(gpu::DType::u32, {int64_t(bytes / 4)});
  gpu::Recorder rec(ctx);
  rec.fill(src, 0x3f800000u);
  rec.run();
  rec.set_timing(true);
  auto& p = ctx.pipeline("copy_u32x4", {{"local_size_x", 64}});
  const uint32_t n4 = uint32_t(bytes / 16);
  const uint32_t groups = (n4 + 255) / 256;
  for (int r = 0; r < o.reps + 1; ++r)
    rec.dispatch(p, {gpu::in(src, 4), gpu::out(dst)}, n4, groups, 1, 1, "copy_u32x4");
  rec.run();
  const double kernel_gbps = 2.0 * double(bytes) / (best_gpu_us(rec, "copy_u32x4") * 1e3);

  double best_copy = 1e30;
  for (int r = 0; r < o.reps + 1; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    rec.copy(src, dst);
    rec.run();
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (r) best_copy = std::min(best_copy, s);
  }
  const double copy_gbps = 2.0 * double(bytes) / best_copy * 1e-9;
  const double memcpy_gbps = baseline::memcpy_gbps(bytes, o.reps);
  std::printf("\ncopy %zu MiB (GB/s = read + write)   %10s %10s %8s\n", bytes >> 20, "GB/s", "memcpy", "ratio");
  std::printf("  texel-read kernel                  %10.1f %10.1f %8.3f\n", kernel_gbps, memcpy_gbps,
              kernel_gbps / memcpy_gbps);
  std::printf("  vkCmdCopyBuffer (+submit, wall)    %10.1f %10.1f %8.3f\n", copy_gbps, memcpy_gbps,
              copy_gbps / memcpy_gbps);
  return {{"bytes", bytes},
          {"kernel_gbps", kernel_gbps},
          {"copy_buffer_gbps", copy_gbps},
          {"memcpy_gbps", memcpy_gbps},
          {"kernel_ratio", kernel_gbps / memcpy_gbps},
          {"copy_buffer_ratio", copy_gbps / memcpy_gbps}};
}

nlohmann::json bench_dispatch(gpu::Context& ctx, const BenchOptions& o) {
  const int n = o.quick ? 50 : 1000;
  gpu::Arena arena(ctx, "bench", gpu::MemoryKind::device, 1u << 20);
  auto t = arena.tensor(gpu::DType::u32, {16});
  gpu::Recorder rec(ctx);
  rec.fill(t, 0);
  auto& p = ctx.pipeline("noop");
  rec.dispatch(p, {gpu::inout(t)}, 1, 1, 1, "noop");
  rec.run();  // JIT
  double best = 1e30, best_submit = 1e30;
  for (int r = 0; r < 3; ++r) {
    auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) rec.dispatch(p, {gpu::inout(t)}, 1, 1, 1, "noop");
    rec.run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n);
    for (int i = 0; i < 20; ++i) {  // the first also resets the long command buffer above
      t0 = std::chrono::steady_clock::now();
      rec.dispatch(p, {gpu::inout(t)}, 1, 1, 1, "noop");
      rec.run();
      best_submit = std::min(best_submit, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::printf(
      "\ndispatch: %.2f µs per dispatch (%d dependent dispatches in one batch, wall); "
      "%.1f µs to record, submit and wait for a one-dispatch batch\n",
      best * 1e6, n, best_submit * 1e6);
  return {{"us_per_dispatch", best * 1e6}, {"dispatches", n}, {"us_single_batch", best_submit * 1e6}};
}

}  // namespace esam::cli
