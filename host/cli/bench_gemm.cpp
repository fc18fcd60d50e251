// esam bench gemm: GFLOP/s of ops::gemm at the ESAM-relevant shapes vs Eigen with 2 threads.
#include <cstdio>
#include <random>

#include "baseline/cpu_baseline.h"
#include "cli/bench_cases.h"
#include "esam/ops/gemm.h"

namespace esam::cli {

double best_gpu_us(const gpu::Recorder& rec, const std::string& label) {
  double best = 1e30;
  for (auto& t : rec.timings())
    if (t.label == label) best = std::min(best, t.gpu_us);
  return best;
}

double gpu_total_us(const gpu::Recorder& rec) {
  double s = 0;
  for (auto& t : rec.timings()) s += t.gpu_us;
  return s;
}

void fill_random(gpu::Context& ctx, const gpu::Tensor& t, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(size_t(t.numel()));
  for (auto& x : v) x = d(rng);
  ctx.upload(t, v.data(), v.size() * 4);
}

nlohmann::json bench_gemm(gpu::Context& ctx, const BenchOptions& o) {
  struct Shape {
    uint32_t M, K, N;
    const char* what;
  };
  std::vector<Shape> shapes = {{1024, 1024, 1024, "square"},
                               {20000, 1728, 64, "im2col conv 3x3x3, 64 ch"},
                               {20000, 99, 256, "point mask MLP, K=99"}};
  if (o.quick) shapes = {{128, 64, 64, "square"}, {300, 108, 16, "conv"}, {200, 99, 32, "K=99"}};
  std::printf("\ngemm C = A·Bᵀ (fp32)     %12s %14s %8s  path\n", "esam GFLOP/s", "Eigen GFLOP/s", "ratio");
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& s : shapes) {
    gpu::Arena arena(ctx, "bench", gpu::MemoryKind::device, 256ull << 20);
    auto A = arena.tensor(gpu::DType::f32, {s.M, s.K});
    auto B = arena.tensor(gpu::DType::f32, {s.N, s.K});
    auto C = arena.tensor(gpu::DType::f32, {s.M, s.N});
    fill_random(ctx, A, 1);
    fill_random(ctx, B, 2);
    gpu::Recorder rec(ctx);
    rec.set_timing(true);
    ops::gemm(rec, A, B, nullptr, C);  // warm-up: the first dispatch carries the JIT on lavapipe
    rec.run();
    for (int r = 0; r < o.reps; ++r) ops::gemm(rec, A, B, nullptr, C);
    rec.run();
    const double flop = 2.0 * s.M * s.N * s.K;
    const double gpu_gflops = flop / (best_gpu_us(rec, "gemm") * 1e3);
    const double cpu_gflops = flop / (baseline::eigen_gemm_seconds(s.M, s.N, s.K, 2, o.reps) * 1e9);
    const char* path = s.K % 4 == 0 ? "rgba32f texels" : "r32f texels";
    char name[64];
    std::snprintf(name, sizeof name, "%ux%ux%u", s.M, s.K, s.N);
    std::printf("  %-22s %12.1f %14.1f %8.3f  %s\n", name, gpu_gflops, cpu_gflops, gpu_gflops / cpu_gflops, path);
    rows.push_back({{"M", s.M},
                    {"K", s.K},
                    {"N", s.N},
                    {"case", s.what},
                    {"gflops", gpu_gflops},
                    {"eigen_gflops", cpu_gflops},
                    {"ratio", gpu_gflops / cpu_gflops},
                    {"path", path}});
  }
  return rows;
}

}  // namespace esam::cli
