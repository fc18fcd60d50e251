// Part of `esam bench spconv`: the sparse-conv kernels on neighbour tables where every one of the 27
// offsets is present (random input rows), i.e. their rate without absent pairs, partly filled slot groups
// or tile-plan waste. It separates a kernel's own per-FMA efficiency from what a real map's sparsity costs
// it: the pair-list kernel reads and writes an output row once per pair, the tile kernel once per row.
#include <algorithm>
#include <cstdio>
#include <random>

#include "cli/bench_cases.h"
#include "esam/sparse/conv.h"
#include "esam/sparse/sparse_tile_plan.h"

namespace esam::cli {

namespace {

// Best total GPU time (µs) of one conv among `reps` timed runs after a warm-up (the JIT).
double best_conv_us(gpu::Recorder& rec, const gpu::Tensor& in, const sparse::KernelMap& map, const gpu::Tensor& w,
                    const gpu::Tensor& out, int reps) {
  double best = 1e30;
  for (int r = 0; r < reps + 1; ++r) {
    sparse::sparse_conv(rec, in, map, w, out);
    rec.run();
    if (r > 0) best = std::min(best, gpu_total_us(rec));
  }
  return best;
}

}  // namespace

nlohmann::json bench_spconv_full_tables(gpu::Context& ctx, const BenchOptions& o, double dense_gflops) {
  const uint32_t n = o.quick ? 400 : 2000, volume = 27;
  nlohmann::json rows = nlohmann::json::array();
  std::printf("  full 27-offset tables (%u rows, every pair present, random input rows):\n", n);
  std::printf("  %-10s %-12s %9s %9s %7s\n", "Cin>Cout", "kernel", "conv ms", "GFLOP/s", "ratio");
  for (uint32_t ch : {64u, 96u}) {
    std::mt19937 rng(7 + ch);
    std::uniform_int_distribution<int32_t> pick(0, int32_t(n) - 1);
    std::vector<int32_t> nbr(size_t(n) * volume);
    for (auto& v : nbr) v = pick(rng);
    gpu::Arena arena(ctx, "bench full tables", gpu::MemoryKind::device, 8ull << 20);
    auto in = arena.tensor(gpu::DType::f32, {n, ch});
    auto w = arena.tensor(gpu::DType::f32, {volume, ch, ch});
    auto out = arena.tensor(gpu::DType::f32, {n, ch});
    fill_random(ctx, in, 11);
    fill_random(ctx, w, 12);
    sparse::KernelMap map;
    map.volume = volume;
    map.n_in = map.n_out = n;
    map.neighbors = arena.tensor(gpu::DType::i32, {n, volume});
    ctx.upload(map.neighbors, nbr.data(), nbr.size() * 4);
    gpu::Recorder rec(ctx);
    rec.set_timing(true);
    sparse::KernelMap tiled = map;  // one part of all 27 offsets: every tile has them all
    sparse::plan_tiles(rec, arena, tiled, volume);
    rec.run();
    const double flops = 2.0 * double(n) * volume * ch * ch;
    for (const auto& [name, m] : {std::pair<const char*, const sparse::KernelMap*>{"pair lists", &map},
                                  std::pair<const char*, const sparse::KernelMap*>{"tiles", &tiled}}) {
      const double us = best_conv_us(rec, in, *m, w, out, o.reps);
      const double gflops = flops / (us * 1e3);
      const std::string shape = std::to_string(ch) + ">" + std::to_string(ch);
      std::printf("  %-10s %-12s %9.3f %9.1f %7.2f\n", shape.c_str(), name, us * 1e-3, gflops, gflops / dense_gflops);
      rows.push_back({{"cin", ch},
                      {"cout", ch},
                      {"rows", n},
                      {"kernel", name},
                      {"conv_ms", us * 1e-3},
                      {"gflops", gflops},
                      {"ratio_to_dense", gflops / dense_gflops}});
    }
  }
  return rows;
}

}  // namespace esam::cli
