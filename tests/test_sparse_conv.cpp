// Sparse convolution kernels (pair lists, tiles, rows for Cin <= 4) vs the naive reference: random neighbour
// tables with many absent pairs, odd channel counts, volumes 1/8/27/125, every epilogue; and against a dense
// conv3d on a full grid, which pins the kernel-offset convention (x fastest, docs/inference.md §3.2).
#include <algorithm>
#include <random>

#include "esam/sparse/conv.h"
#include "esam/sparse/sparse_tile_plan.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/sparse_conv_ref.h"

using namespace esam;
using gpu::DType;

namespace {

// A random output-stationary table: each pair present with probability `density`, every 5th row empty.
std::vector<int32_t> random_map(uint32_t n_out, uint32_t volume, uint32_t n_in, double density, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::uniform_int_distribution<int32_t> pick(0, int32_t(n_in) - 1);
  std::vector<int32_t> nbr(size_t(n_out) * volume, -1);
  for (uint32_t o = 0; o < n_out; ++o)
    for (uint32_t k = 0; k < volume; ++k)
      if (o % 5 != 3 && n_in > 0 && u(rng) < density) nbr[size_t(o) * volume + k] = pick(rng);
  return nbr;
}

struct Case {
  uint32_t n_in, n_out, volume, cin, cout;
  double density = 0.3;
  bool identity = false, affine = false, residual = false, relu = false;
  uint32_t plan = 0;       // > 0: a tile plan with parts of this many offsets (the tile kernel), else the pair lists
  bool single = false;     // at most one pair per row (like an up-sampling map), and the map says so
  bool every_row = false;  // with single: every row has its pair
};

// A table with at most one present offset per row (every 5th row none unless every_row), as upsample_map builds.
std::vector<int32_t> one_pair_map(uint32_t n_out, uint32_t volume, uint32_t n_in, uint32_t seed, bool every_row) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<uint32_t> k_of(0, volume - 1);
  std::uniform_int_distribution<int32_t> pick(0, int32_t(n_in) - 1);
  std::vector<int32_t> nbr(size_t(n_out) * volume, -1);
  for (uint32_t o = 0; o < n_out; ++o)
    if ((every_row || o % 5 != 3) && n_in > 0) nbr[size_t(o) * volume + k_of(rng)] = pick(rng);
  return nbr;
}

// The same case on the tile kernel, with parts of `pv` offsets.
Case planned(Case c, uint32_t pv) {
  c.plan = pv;
  return c;
}

std::string describe(const Case& c) {
  return "n_in=" + std::to_string(c.n_in) + " n_out=" + std::to_string(c.n_out) + " vol=" + std::to_string(c.volume) +
         " cin=" + std::to_string(c.cin) + " cout=" + std::to_string(c.cout) + (c.identity ? " identity" : "") +
         (c.affine ? " affine" : "") + (c.residual ? " residual" : "") + (c.relu ? " relu" : "") +
         (c.plan ? " tiles of parts " + std::to_string(c.plan) : "") + (c.single ? " one pair per row" : "");
}

// Runs one case on the GPU and returns its output (also checked against the reference).
std::vector<float> run_case(const Case& c, uint32_t seed) {
  auto in = test::random_floats(size_t(c.n_in) * c.cin, seed);
  auto w = test::random_floats(size_t(c.volume) * c.cin * c.cout, seed + 1);
  auto scale = test::random_floats(c.cout, seed + 2, 0.5f, 2.f);
  auto shift = test::random_floats(c.cout, seed + 3);
  auto res = test::random_floats(size_t(c.n_out) * c.cout, seed + 4);
  std::vector<int32_t> nbr;
  if (!c.identity)
    nbr = c.single ? one_pair_map(c.n_out, c.volume, c.n_in, seed + 5, c.every_row)
                   : random_map(c.n_out, c.volume, c.n_in, c.density, seed + 5);

  sparse::KernelMap map;
  map.volume = c.volume;
  map.n_in = c.n_in;
  map.n_out = c.n_out;
  map.identity = c.identity;
  map.one_pair_per_row = c.single;
  if (!c.identity) map.neighbors = test::upload(DType::i32, {c.n_out, c.volume}, nbr);
  auto In = test::upload(DType::f32, {c.n_in, c.cin}, in);
  auto W = c.identity ? test::upload(DType::f32, {c.cin, c.cout}, w)
                      : test::upload(DType::f32, {c.volume, c.cin, c.cout}, w);
  auto Scale = test::upload(DType::f32, {c.cout}, scale);
  auto Shift = test::upload(DType::f32, {c.cout}, shift);
  auto Res = test::upload(DType::f32, {c.n_out, c.cout}, res);
  auto Out = test::arena().tensor(DType::f32, {c.n_out, c.cout});
  sparse::ConvEpilogue epi;
  if (c.affine) epi.scale = &Scale, epi.shift = &Shift;
  if (c.residual) epi.residual = &Res;
  epi.relu = c.relu;

  gpu::Recorder rec(test::ctx());
  if (c.plan) {
    sparse::plan_tiles(rec, test::arena(), map, c.plan);
    EXPECT_EQ(map.parts > 0, c.n_out > 0) << describe(c);
  }
  sparse::sparse_conv(rec, In, map, W, Out, epi);
  rec.run();
  auto got = test::download<float>(Out);
  auto want =
      ref::sparse_conv(in, c.identity ? nullptr : &nbr, w, c.n_out, c.volume, c.cin, c.cout,
                       c.affine ? &scale : nullptr, c.affine ? &shift : nullptr, c.residual ? &res : nullptr, c.relu);
  test::expect_close(got, want, 1e-6, describe(c));
  return got;
}

}  // namespace

TEST(KernelSparseConv, OddChannelCountsAllVolumes) {
  const uint32_t chans[] = {1, 3, 5, 32, 67, 96};
  uint32_t seed = 10;
  for (uint32_t vol : {8u, 27u, 125u})
    for (uint32_t cin : chans)
      for (uint32_t cout : chans) {
        // Keep each case near 10^5..10^6 multiply-adds: fewer rows for the wide channel pairs.
        const uint32_t n_out = cin * cout >= 2000 ? 37 : 75;
        const double density = vol == 125 ? 0.12 : vol == 8 ? 0.5 : 0.27;
        const Case c{n_out + 11, n_out, vol, cin, cout, density};
        run_case(c, seed += 7);
        // The tile kernel (half of the channel pairs: each new shape is a pipeline to compile): one part for
        // K = 2 (as the builders plan up-sampling maps; two parts for odd Cout), z planes for 3³, five parts
        // for 5³.
        if ((cin + cout) % 2 == 0) run_case(planned(c, vol == 8 ? (cout % 2 ? 4 : 8) : vol == 27 ? 9 : 25), seed += 7);
      }
}

TEST(KernelSparseConv, IdentityOneByOne) {
  uint32_t seed = 300;
  for (uint32_t cin : {1u, 3u, 32u, 67u, 96u})
    for (uint32_t cout : {1u, 5u, 32u, 96u}) run_case({101, 101, 1, cin, cout, 1.0, true}, seed += 5);
}

TEST(KernelSparseConv, EveryEpilogueCombination) {
  uint32_t seed = 500;
  for (int e = 0; e < 8; ++e)
    for (bool vec : {true, false})
      for (bool identity : {false, true}) {
        Case c{70, 70, identity ? 1u : 27u, vec ? 32u : 5u, vec ? 64u : 67u, 0.3, identity};
        c.affine = e & 1, c.residual = e & 2, c.relu = e & 4;
        run_case(c, seed += 11);
        // Tiles in three parts: the epilogue must come once, after the last part.
        if (!identity && (e == 0 || e == 3 || e == 5 || e == 7)) run_case(planned(c, 9), seed += 11);
      }
}

TEST(KernelSparseConv, DenseNeighbourhoodsAndManyRowBlocks) {
  // Every pair present, several row blocks and column workgroups, and the largest channel counts.
  run_case({300, 300, 27, 64, 64, 1.0}, 700);
  run_case({100, 90, 8, 384, 384, 0.4, false, true, true, true}, 701);
  run_case({200, 150, 27, 128, 96, 0.26, false, true, false, true}, 702);
  // 16 columns per lane (Cout >= 128), with pair lists that end in partial rest groups.
  run_case({260, 230, 27, 64, 128, 0.3, false, true, true, true}, 703);
  // The tile kernel on the same shapes, and a transposed-like table (one pair per row) of the K = 2 maps.
  run_case(planned({300, 300, 27, 64, 64, 1.0}, 27), 704);
  run_case(planned({100, 90, 8, 384, 384, 0.4, false, true, true, true}, 8), 705);
  run_case(planned({260, 230, 27, 64, 128, 0.3, false, true, true, true}, 9), 706);
  run_case(planned({500, 410, 8, 96, 96, 0.125}, 8), 707);
}

TEST(KernelSparseConv, LargeRowPools) {
  // Enough rows for the largest pool of 128 rows per invocation (small channels keep it cheap), with a
  // partly filled last pool.
  run_case({5000, 4500, 27, 5, 12, 0.26, false, true, true, true}, 750);  // Cin > 4: not the row kernel
  run_case({4500, 4200, 8, 6, 5, 0.5}, 751);
  // 3³ maps of at least 1,024 rows start from pools of 800 (halved to 4 workgroups, or rounded to 8 and 16).
  run_case({1500, 1300, 27, 16, 16, 0.26, false, true, true, true}, 752);
  run_case({4400, 4200, 27, 16, 8, 0.26}, 753);
}

// Cin <= 4 takes the row kernel (shaders/sparse_conv_rows.comp: every offset of the table walked, absent ones
// adding zero); the channel sweep above covers Cin 1 and 3 at every volume. Here: each epilogue, a last
// invocation with fewer rows than its block, several column blocks, the 5³ input conv's shape, reruns.
TEST(KernelSparseConv, RowKernelForFewInputChannels) {
  uint32_t seed = 1200;
  for (int e = 0; e < 8; ++e) {  // vec4 and scalar outputs alternate (each variant is a pipeline to compile)
    Case c{90, 83, 27, e % 2 ? 4u : 2u, e % 4 < 2 ? 64u : 67u, 0.3};
    c.affine = e & 1, c.residual = e & 2, c.relu = e & 4;
    run_case(c, seed += 13);
  }
  run_case({700, 1001, 125, 3, 32, 0.12, false, true, false, true}, 1300);  // conv0: 5³, RGB -> 32
  run_case({300, 250, 27, 4, 96, 0.6}, 1301);                               // three blocks of 32 columns
  run_case({300, 257, 8, 1, 5, 1.0}, 1302);                                 // every pair present
  const Case c{400, 333, 125, 3, 32, 0.12, false, true, true, true};
  test::expect_equal(run_case(c, 1303), run_case(c, 1303), "rerun on the row kernel");
}

// Maps with at most one pair per row (up-sampling maps) write each row once: every epilogue, vec4 and scalar
// columns, pools with partial rest groups, rows without a pair (the epilogue of 0).
TEST(KernelSparseConv, OnePairPerRowMaps) {
  uint32_t seed = 1400;
  for (int e = 0; e < 8; ++e) {
    Case c{300, 1100, 8, e % 2 ? 96u : 35u, e % 4 < 2 ? 96u : 67u};
    c.affine = e & 1, c.residual = e & 2, c.relu = e & 4, c.single = true;
    run_case(c, seed += 17);
  }
  Case big{2000, 4171, 8, 16, 24, 0.0, false, true, true, true};
  big.single = true;
  run_case(big, 1500);
  for (uint32_t n_out : {96u, 4171u}) {  // every row paired, as in the U-Net's up-sampling maps
    Case full{500, n_out, 8, 32, 96, 0.0, false, true, true, true};
    full.single = full.every_row = true;
    run_case(full, 1600 + n_out);
  }
  Case none{40, 30, 8, 8, 8, 0.0, false, true, true, true};  // no inputs: every row is the epilogue of 0
  none.single = true;
  none.n_in = 0;
  run_case(none, 1501);
  const Case again = big;
  test::expect_equal(run_case(again, 1502), run_case(again, 1502), "rerun with one pair per row");
}

TEST(KernelSparseConv, EmptyCases) {
  run_case({20, 0, 27, 32, 32}, 800);                                  // no outputs: nothing to do
  run_case({0, 17, 27, 8, 12, 0.5, false, true, true, true}, 801);     // no inputs: epilogue of 0
  run_case({40, 33, 27, 16, 16, 0.0, false, true, false, true}, 802);  // a table of -1 only
  run_case(planned({0, 17, 8, 8, 12, 0.5, false, true, true, true}, 8), 803);
  run_case(planned({40, 33, 27, 16, 16, 0.0, false, true, false, true}, 9), 804);
  run_case(planned({20, 0, 8, 32, 32}, 8), 805);
  run_case({0, 17, 27, 3, 12, 0.5, false, true, true, true}, 806);  // the row kernel with no inputs
  run_case({40, 33, 125, 3, 32, 0.0, false, true, false, true}, 807);
  run_case({20, 0, 125, 3, 32}, 808);
}

TEST(KernelSparseConv, DeterministicRerun) {
  const Case c{500, 400, 27, 32, 48, 0.3, false, true, true, true};
  auto a = run_case(c, 900);
  auto b = run_case(c, 900);
  test::expect_equal(a, b, "rerun");
  test::expect_equal(run_case(planned(c, 9), 900), run_case(planned(c, 9), 900), "rerun on tiles");
}

// A fully occupied X×Y×Z grid; voxel (x, y, z) is row x + X·(y + Y·z). The dense reference uses PyTorch's
// conv3d layout with the grid as [C][z][y][x], so W[k] with k = ix + K·iy + K²·iz (x fastest) must equal
// torch_weight[:, :, iz, iy, ix] and the neighbour of o through k is o + (ix, iy, iz) - K/2.
TEST(KernelSparseConv, MatchesDenseConv3dOnFullGrid) {
  const uint32_t X = 6, Y = 5, Z = 7, V = X * Y * Z;
  struct Dense {
    uint32_t K, cin, cout;
  };
  uint32_t seed = 1000;
  for (Dense d : {Dense{3, 8, 12}, Dense{3, 3, 5}, Dense{5, 3, 32}}) {
    const uint32_t K = d.K, vol = K * K * K;
    const int r = int(K / 2);
    auto grid_in = test::random_floats(size_t(d.cin) * V, seed += 3);            // [Cin][z][y][x]
    auto torch_w = test::random_floats(size_t(d.cout) * d.cin * vol, seed + 1);  // [Cout][Cin][kz][ky][kx]
    std::vector<float> feats(size_t(V) * d.cin), w(size_t(vol) * d.cin * d.cout);
    for (uint32_t v = 0; v < V; ++v)
      for (uint32_t c = 0; c < d.cin; ++c) feats[size_t(v) * d.cin + c] = grid_in[size_t(c) * V + v];
    std::vector<int32_t> nbr(size_t(V) * vol, -1);
    for (uint32_t k = 0; k < vol; ++k) {
      const int ix = int(k % K), iy = int(k / K % K), iz = int(k / (K * K));
      for (uint32_t ci = 0; ci < d.cin; ++ci)
        for (uint32_t co = 0; co < d.cout; ++co)
          w[(size_t(k) * d.cin + ci) * d.cout + co] = torch_w[(((size_t(co) * d.cin + ci) * K + iz) * K + iy) * K + ix];
      for (int z = 0; z < int(Z); ++z)
        for (int y = 0; y < int(Y); ++y)
          for (int x = 0; x < int(X); ++x) {
            const int sx = x + ix - r, sy = y + iy - r, sz = z + iz - r;
            if (sx < 0 || sy < 0 || sz < 0 || sx >= int(X) || sy >= int(Y) || sz >= int(Z)) continue;
            nbr[size_t(x + X * (y + Y * z)) * vol + k] = sx + int(X) * (sy + int(Y) * sz);
          }
    }
    sparse::KernelMap map;
    map.volume = vol, map.n_in = V, map.n_out = V;
    map.neighbors = test::upload(DType::i32, {V, vol}, nbr);
    auto In = test::upload(DType::f32, {V, d.cin}, feats);
    auto W = test::upload(DType::f32, {vol, d.cin, d.cout}, w);
    auto Out = test::arena().tensor(DType::f32, {V, d.cout});
    gpu::Recorder rec(test::ctx());
    sparse::sparse_conv(rec, In, map, W, Out);
    rec.run();
    auto got = test::download<float>(Out);
    auto dense = ref::dense_conv3d(grid_in, torch_w, d.cin, d.cout, Z, Y, X, K);  // D = z, H = y, W = x
    std::vector<double> want(size_t(V) * d.cout);
    for (uint32_t v = 0; v < V; ++v)
      for (uint32_t co = 0; co < d.cout; ++co) want[size_t(v) * d.cout + co] = dense[size_t(co) * V + v];
    test::expect_close(got, want, 1e-6, "K=" + std::to_string(K) + " cin=" + std::to_string(d.cin));
  }
}

TEST(KernelSparseConv, FoldBatchNormMatchesEvalBatchNorm) {
  const uint32_t C = 24;
  auto gamma = test::random_floats(C, 1), beta = test::random_floats(C, 2), mean = test::random_floats(C, 3);
  auto var = test::random_floats(C, 4, 0.1f, 3.f);
  auto f = sparse::fold_batchnorm(gamma, beta, mean, var);
  auto x = test::random_floats(C, 5, -4.f, 4.f);
  std::vector<float> got(C);
  std::vector<double> want(C);
  for (uint32_t c = 0; c < C; ++c) {
    got[c] = x[c] * f.scale[c] + f.shift[c];
    want[c] = (double(x[c]) - mean[c]) / std::sqrt(double(var[c]) + 1e-5) * gamma[c] + beta[c];
  }
  test::expect_close(got, want, 1e-6, "folded BN");
}

TEST(KernelSparseConv, BadArgumentsAreClearErrors) {
  auto In = test::arena().tensor(DType::f32, {10, 8});
  auto Out = test::arena().tensor(DType::f32, {6, 4});
  auto W = test::arena().tensor(DType::f32, {27, 8, 4});
  auto Wbad = test::arena().tensor(DType::f32, {27, 4, 8});
  auto Nbr = test::arena().tensor(DType::i32, {6, 27});
  sparse::KernelMap map;
  map.volume = 27, map.n_in = 10, map.n_out = 6, map.neighbors = Nbr;
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { sparse::sparse_conv(rec, In, map, Wbad, Out); }, "must be [K^3, Cin, Cout]");
  sparse::KernelMap wrong = map;
  wrong.n_in = 11;
  test::expect_error([&] { sparse::sparse_conv(rec, In, wrong, W, Out); }, "does not match");
  auto Scale = test::arena().tensor(DType::f32, {4});
  sparse::ConvEpilogue only_scale;
  only_scale.scale = &Scale;
  test::expect_error([&] { sparse::sparse_conv(rec, In, map, W, Out, only_scale); }, "scale and shift come together");
  sparse::ConvEpilogue in_place;
  in_place.residual = &Out;
  test::expect_error([&] { sparse::sparse_conv(rec, In, map, W, Out, in_place); }, "must not overlap");
}
