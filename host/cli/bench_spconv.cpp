// esam bench spconv: the ESAM backbone's sparse-conv layer shapes (docs/inference.md §3.3) on a real frame — 20,000
// points of ../shared/data/livingroom1-micro frame 0 voxelised at 2 cm — with kernel-map build time,
// conv time, effective GFLOP/s (2 · pairs · Cin · Cout / time) and the ratio to the dense GEMM of the
// same run.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "cli/bench_cases.h"
#include "esam/error.h"
#include "esam/ops/gemm.h"
#include "esam/sparse/conv.h"
#include "esam/sparse/coordinate_manager.h"
#include "esam/sparse/sparse_voxelize.h"
#include "io/sequence.h"

namespace esam::cli {

namespace {

struct Layer {
  const char* name;
  int level;  // 0..4 = stride 1..16 (of the output)
  char kind;  // 's' submanifold, 'd' stride-2 down (input level-1), 'u' transposed up (input level+1)
  uint32_t K, dilation, cin, cout;
};

const Layer kLayers[] = {
    {"conv0p1s1 5x5x5", 0, 's', 5, 1, 3, 32},
    {"conv1p1s2", 1, 'd', 2, 1, 32, 32},
    {"block1", 1, 's', 3, 1, 32, 32},
    {"conv2p2s2", 2, 'd', 2, 1, 32, 32},
    {"block2 (first)", 2, 's', 3, 1, 32, 64},
    {"block2", 2, 's', 3, 1, 64, 64},
    {"adapter d3 (level 1)", 2, 's', 3, 3, 64, 64},
    {"conv3p4s2", 3, 'd', 2, 1, 64, 64},
    {"block3 (first)", 3, 's', 3, 1, 64, 128},
    {"block3", 3, 's', 3, 1, 128, 128},
    {"conv4p8s2", 4, 'd', 2, 1, 128, 128},
    {"block4 (first)", 4, 's', 3, 1, 128, 256},
    {"block4", 4, 's', 3, 1, 256, 256},
    {"convtr4p16s2", 3, 'u', 2, 1, 256, 256},
    {"block5 (first)", 3, 's', 3, 1, 384, 256},
    {"block5", 3, 's', 3, 1, 256, 256},
    {"convtr5p8s2", 2, 'u', 2, 1, 256, 128},
    {"block6 (first)", 2, 's', 3, 1, 192, 128},
    {"block6", 2, 's', 3, 1, 128, 128},
    {"convtr6p4s2", 1, 'u', 2, 1, 128, 96},
    {"block7 (first)", 1, 's', 3, 1, 128, 96},
    {"block7", 1, 's', 3, 1, 96, 96},
    {"convtr7p2s2", 0, 'u', 2, 1, 96, 96},
    {"block8 (first)", 0, 's', 3, 1, 128, 96},
    {"block8", 0, 's', 3, 1, 96, 96},
};

uint64_t count_pairs(gpu::Context& ctx, const sparse::KernelMap& m) {
  if (m.identity) return m.n_out;
  std::vector<int32_t> nb(size_t(m.n_out) * m.volume);
  ctx.download(m.neighbors, nb.data(), nb.size() * 4);
  uint64_t n = 0;
  for (int32_t v : nb) n += v >= 0;
  return n;
}

// A real frame if the shared data is there, else a synthetic room-like shell of the same size.
io::PointCloud bench_frame(size_t n) {
  for (const char* dir : {"../shared/data/livingroom1-micro", "../../shared/data/livingroom1-micro"})
    if (std::filesystem::exists(std::string(dir) + "/trajectory.log"))
      return io::sample_points(io::load_frame_points(io::open_sequence(dir), 0), n, 0);
  std::printf("  (../shared/data not found: using a synthetic box room of %zu points)\n", n);
  io::PointCloud pc;
  std::mt19937 rng(0);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (size_t i = 0; i < n; ++i) {
    float a = u(rng) * 4.f, b = u(rng) * 2.5f;
    int face = int(rng() % 3);
    float p[3] = {face == 0 ? a : (face == 1 ? 0.f : a), face == 0 ? 3.f : b * 1.2f, face == 2 ? 0.f : b};
    pc.xyz.insert(pc.xyz.end(), p, p + 3);
    pc.rgb.insert(pc.rgb.end(), {128.f, 128.f, 128.f});
  }
  return pc;
}

// GPU time of a kernel-map build as a frame pays it: in a manager reset since its last build (the model keeps
// one manager and resets it every frame, so each map is built once per frame into memory that earlier frames
// already touched): the best of `reps` builds after a warm-up build (lavapipe compiles a pipeline at its first
// dispatch). Timings accumulate over every batch of the build, fills included: a down-sampling build submits
// itself (its output count sizes the result), then records its tile plan, which the run here executes.
// `prelude` (untimed) first builds what the frame has built before this map in the same manager (the
// coarser levels' coordinates and the tables they hand over, see bench_spconv). In a frame every map build
// but conv0's is recorded after other work of the batch it runs in (a down-sampling submits the convs
// recorded before it; the other maps follow a conv), and on lavapipe a batch's first command costs more
// than the same command later on: unless `first_in_batch`, a 16-byte fill opens the build's batch and
// is not counted (a conv's time, the best of its reps after the first in one batch, leaves it out likewise).
template <class Prelude, class Build>
double best_frame_build_us(gpu::Recorder& rec, int reps, bool first_in_batch, Prelude prelude, Build build) {
  double best = 1e300;
  sparse::CoordinateManager manager(rec.context());
  gpu::Arena opener_arena(rec.context(), "opener", gpu::MemoryKind::device, 1 << 16);
  const gpu::Tensor opener = opener_arena.tensor(gpu::DType::u32, {4});
  for (int r = 0; r < reps + 1; ++r) {
    manager.reset();
    auto state = prelude(manager);
    rec.run();
    rec.clear_timings();
    rec.accumulate_timings(true);
    if (!first_in_batch) rec.fill(opener, 0);
    build(manager, state);
    rec.run();
    rec.accumulate_timings(false);
    double total = gpu_total_us(rec);
    if (!first_in_batch) total -= rec.timings().front().gpu_us;
    if (r > 0) best = std::min(best, total);
    if (r == reps && std::getenv("ESAM_BENCH_BREAKDOWN"))  // developer aid: where a map build's time goes
      for (auto& t : rec.timings()) std::printf("    map step %-28s %8.1f us\n", t.label.c_str(), t.gpu_us);
  }
  return best;
}

// Best rate of `reps` timed dense GEMMs A [M, K] x B [N, K]^T after a warm-up run (it carries the JIT).
double dense_gemm_gflops(gpu::Recorder& rec, const gpu::Tensor& A, const gpu::Tensor& B, const gpu::Tensor& C,
                         int reps) {
  for (int r = 0; r < reps + 1; ++r) ops::gemm(rec, A, B, nullptr, C);
  rec.run();
  return 2.0 * double(A.shape[0]) * double(B.shape[0]) * double(A.shape[1]) / (best_gpu_us(rec, "gemm") * 1e3);
}

}  // namespace

nlohmann::json bench_spconv(gpu::Context& ctx, const BenchOptions& o) {
  const size_t n_points = o.quick ? 3000 : 20000;
  io::PointCloud pc = bench_frame(n_points);
  gpu::Arena arena(ctx, "bench", gpu::MemoryKind::device, 64ull << 20);
  gpu::Recorder rec(ctx);
  rec.set_timing(true);

  // Dense GEMM reference rate of this run (the im2col shape of a 3x3x3 conv at 64 channels).
  const uint32_t gM = o.quick ? 2000 : 20000, gK = 1728, gN = 64;
  auto A = arena.tensor(gpu::DType::f32, {gM, gK}), B = arena.tensor(gpu::DType::f32, {gN, gK});
  auto Cg = arena.tensor(gpu::DType::f32, {gM, gN});
  fill_random(ctx, A, 1);
  fill_random(ctx, B, 2);
  // At least 10 timed runs, once before and once after the layers: the ratios divide by the better of the
  // two, so a VM that slows down during the run cannot flatter them (shared VMs drift).
  auto measure_dense = [&] { return dense_gemm_gflops(rec, A, B, Cg, std::max(o.reps, 10)); };
  const double dense_before = measure_dense();

  auto pts = arena.tensor(gpu::DType::f32, {int64_t(pc.size()), 3});
  auto rgb = arena.tensor(gpu::DType::f32, {int64_t(pc.size()), 3});
  ctx.upload(pts, pc.xyz.data(), pts.bytes());
  ctx.upload(rgb, pc.rgb.data(), rgb.bytes());
  // Every timed build below is the second of two: lavapipe compiles a pipeline at its first dispatch.
  sparse::voxelize(rec, arena, pts, rgb, 0.02f);
  sparse::Voxelization vox = sparse::voxelize(rec, arena, pts, rgb, 0.02f);
  const double voxelize_us = gpu_total_us(rec);

  sparse::CoordinateManager cm(ctx);
  std::vector<gpu::Tensor> level_coords = {vox.voxels.coords};
  std::vector<double> down_build_us = {0};
  const auto no_prelude = [](sparse::CoordinateManager&) { return 0; };
  for (int l = 1; l < 5; ++l) {
    down_build_us.push_back(best_frame_build_us(
        rec, o.reps, false, no_prelude,
        [&](sparse::CoordinateManager& built, int) { built.downsample(rec, level_coords.back(), 1u << (l - 1)); }));
    const auto& d = cm.downsample(rec, level_coords.back(), 1u << (l - 1));
    level_coords.push_back(d.coords);
  }
  std::printf(
      "\nspconv on %zu points -> voxels per stride 1/2/4/8/16: %lld / %lld / %lld / %lld / %lld "
      "(voxelise %.2f ms)\n",
      pc.size(), (long long)level_coords[0].shape[0], (long long)level_coords[1].shape[0],
      (long long)level_coords[2].shape[0], (long long)level_coords[3].shape[0], (long long)level_coords[4].shape[0],
      voxelize_us * 1e-3);
  std::printf("  dense GEMM %ux%ux%u before the layers: %.1f GFLOP/s\n", gM, gK, gN, dense_before);

  nlohmann::json rows = nlohmann::json::array();
  // A frame's coordinates up to a level in one manager, as the backbone makes them (voxels, then each
  // down-sampling of the previous level), with the tables the down-samplings hand over. At level 0 the
  // frame's first map is conv0's 5³ one: every later map there finds the table it built.
  const auto frame_levels = [&](int top, bool level0_hashed) {
    return [&, top, level0_hashed](sparse::CoordinateManager& built) {
      std::vector<gpu::Tensor> c = {level_coords[0]};
      for (int l = 1; l <= top; ++l) c.push_back(built.downsample(rec, c.back(), 1u << (l - 1)).coords);
      if (level0_hashed) built.hash(rec, c[0]);
      return c;
    };
  };
  for (const Layer& L : kLayers) {
    if (!o.layers.empty() && std::none_of(o.layers.begin(), o.layers.end(), [&](const std::string& want) {
          return std::string(L.name).find(want) != std::string::npos;
        }))
      continue;
    const uint32_t stride = 1u << L.level;
    const gpu::Tensor& out_coords = level_coords[size_t(L.level)];
    const sparse::KernelMap* map = nullptr;
    double map_us = 0;
    uint32_t n_in = 0;
    if (L.kind == 's') {
      const bool conv0 = L.level == 0 && L.K == 5;  // the frame's first map, first in its batch
      map_us = best_frame_build_us(rec, o.reps, conv0, frame_levels(L.level, L.level == 0 && !conv0),
                                   [&](sparse::CoordinateManager& built, const std::vector<gpu::Tensor>& c) {
                                     built.submanifold(rec, c[size_t(L.level)], stride, L.K, L.dilation);
                                   });
      map = &cm.submanifold(rec, out_coords, stride, L.K, L.dilation);
      rec.run();
      n_in = map->n_in;
    } else if (L.kind == 'd') {
      map = &cm.downsample(rec, level_coords[size_t(L.level - 1)], stride / 2).map;
      map_us = down_build_us[size_t(L.level)];
      n_in = map->n_in;
    } else {
      map_us = best_frame_build_us(rec, o.reps, false, frame_levels(L.level + 1, false),
                                   [&](sparse::CoordinateManager& built, const std::vector<gpu::Tensor>& c) {
                                     built.upsample(rec, c[size_t(L.level + 1)], c[size_t(L.level)], stride);
                                   });
      map = &cm.upsample(rec, level_coords[size_t(L.level + 1)], out_coords, stride);
      rec.run();
      n_in = map->n_in;
    }
    const uint64_t pairs = count_pairs(ctx, *map);
    gpu::Arena la(ctx, "layer", gpu::MemoryKind::device, 16ull << 20);
    auto in = la.tensor(gpu::DType::f32, {n_in, L.cin});
    auto w = la.tensor(gpu::DType::f32, {int64_t(map->volume), L.cin, L.cout});
    auto out = la.tensor(gpu::DType::f32, {map->n_out, L.cout});
    fill_random(ctx, in, 3);
    fill_random(ctx, w, 4);
    for (int r = 0; r < o.reps + 1; ++r) sparse::sparse_conv(rec, in, *map, w, out);
    rec.run();
    // One conv = its pair-list pre-pass (sparse_conv_pairs) or its first parts (sparse_conv_part) + the last
    // kernel (sparse_conv); best over the timed reps.
    double conv_us = 1e30, acc = 0, prepass_us = 1e30, prepass = 0;
    int seen = 0;
    for (const auto& t : rec.timings()) {
      acc += t.gpu_us;
      if (t.label == "sparse_conv_pairs") prepass += t.gpu_us;
      if (t.label != "sparse_conv") continue;
      if (seen++ > 0) {  // the first rep carried the JIT
        conv_us = std::min(conv_us, acc);
        prepass_us = std::min(prepass_us, prepass);
      }
      acc = prepass = 0;
    }
    const double gflops = 2.0 * double(pairs) * L.cin * L.cout / (conv_us * 1e3);
    // The same FLOPs as one dense GEMM [pairs, Cin] x [Cin, Cout]: what the device's dense kernel does at this
    // layer's short reduction length (Cin instead of the reference shape's 27 * 64).
    double same_shape_gflops = 0;
    if (pairs > 0) {
      gpu::Arena ga_arena(ctx, "same-shape gemm", gpu::MemoryKind::device,
                          (pairs * (L.cin + L.cout) + uint64_t(L.cin) * L.cout) * 4 + (1ull << 20));
      auto ga = ga_arena.tensor(gpu::DType::f32, {int64_t(pairs), L.cin});
      auto gb = ga_arena.tensor(gpu::DType::f32, {L.cout, L.cin});
      auto gc = ga_arena.tensor(gpu::DType::f32, {int64_t(pairs), L.cout});
      fill_random(ctx, ga, 5);
      fill_random(ctx, gb, 6);
      same_shape_gflops = dense_gemm_gflops(rec, ga, gb, gc, o.reps);
    }
    std::printf("  measured %s (%.1f GFLOP/s)\n", L.name, gflops);
    std::fflush(stdout);
    rows.push_back({{"layer", L.name},
                    {"stride", stride},
                    {"K", L.K},
                    {"dilation", L.dilation},
                    {"cin", L.cin},
                    {"cout", L.cout},
                    {"voxels", map->n_out},
                    {"pairs", pairs},
                    {"map_ms", map_us * 1e-3},
                    {"conv_ms", conv_us * 1e-3},
                    {"prepass_ms", prepass_us * 1e-3},
                    {"gflops", gflops},
                    {"same_shape_gemm_gflops", same_shape_gflops},
                    {"map_to_conv", map_us / conv_us}});
  }
  const double dense_after = measure_dense(), dense_gflops = std::max(dense_before, dense_after);
  std::printf("  dense GEMM after the layers: %.1f GFLOP/s; the ratios divide by the better, %.1f\n", dense_after,
              dense_gflops);
  std::printf("  %-22s %6s %5s %9s %8s %10s %10s %9s %9s %7s %12s\n", "layer", "stride", "K", "Cin>Cout", "voxels",
              "pairs", "map ms", "conv ms", "GFLOP/s", "ratio", "same-shape");
  for (auto& r : rows) {
    const double gflops = r["gflops"], same = r["same_shape_gemm_gflops"];
    r["ratio_to_dense"] = gflops / dense_gflops;
    r["ratio_to_same_shape"] = same > 0 ? gflops / same : 0.0;
    const std::string ch = std::to_string(int(r["cin"])) + ">" + std::to_string(int(r["cout"]));
    std::printf("  %-22s %6u %5u %9s %8llu %10llu %10.3f %9.3f %9.1f %7.2f %12.2f\n",
                r["layer"].get<std::string>().c_str(), unsigned(r["stride"]), unsigned(r["K"]), ch.c_str(),
                (unsigned long long)r["voxels"], (unsigned long long)r["pairs"], double(r["map_ms"]),
                double(r["conv_ms"]), gflops, double(r["ratio_to_dense"]), double(r["ratio_to_same_shape"]));
  }
  nlohmann::json result = {{"points", pc.size()},
                           {"dense_gemm_gflops", dense_gflops},
                           {"dense_gemm_gflops_before", dense_before},
                           {"dense_gemm_gflops_after", dense_after},
                           {"voxelize_ms", voxelize_us * 1e-3},
                           {"layers", rows}};
  if (o.layers.empty() || std::find(o.layers.begin(), o.layers.end(), "full") != o.layers.end())
    result["full_tables"] = bench_spconv_full_tables(ctx, o, dense_gflops);
  return result;
}

}  // namespace esam::cli
