// Kernel maps vs the std::map reference: submanifold K = 1, 3 (dilation 1 and 3), 5 at strides 1-8,
// the stride-2 K = 2 down-sampling (coordinates and map) at strides 1-8, the transposed map onto a
// given fine set, empty and single-voxel sets, coordinates near ±2^20 and bit-identical reruns; the hash
// table a one-workgroup down-sampling leaves over its output, and maps built from a given table.
#include <algorithm>

#include "esam/sparse/sparse_hash.h"
#include "esam/sparse/sparse_kernel_map.h"
#include "kernel_expect.h"
#include "sparse_test_util.h"

using namespace esam;
using gpu::DType;
using ref::Coord;

namespace {

void check_submanifold(const std::vector<Coord>& c, uint32_t s, uint32_t K, uint32_t dil, const std::string& what) {
  auto t = test::upload_coords(c);
  gpu::Recorder rec(test::ctx());
  auto m = sparse::submanifold_map(rec, test::arena(), t, s, K, dil);
  rec.run();
  EXPECT_EQ(m.volume, K * K * K) << what;
  EXPECT_EQ(m.n_in, c.size()) << what;
  EXPECT_EQ(m.n_out, c.size()) << what;
  EXPECT_FALSE(m.identity) << what;
  test::expect_equal(test::download<int32_t>(m.neighbors), ref::kernel_map(c, c, K, int32_t(s * dil)), what);
}

// The table a down-sampling leaves over its output (one-workgroup path): each output coordinate finds its
// row, the fine inputs find their row in the reference output set or -1, and the coarse level's submanifold
// and transposed maps built from it equal the references.
void check_down_hash(const sparse::Downsampling& d, const std::vector<Coord>& fine, const ref::DownRef& want,
                     uint32_t s, const std::string& what) {
  ASSERT_GT(d.hash.capacity, 0u) << what;
  ASSERT_GE(d.hash.capacity, 2 * d.map.n_out) << what;
  auto tf = test::upload_coords(fine);
  gpu::Recorder rec(test::ctx());
  auto own = test::arena().tensor(DType::i32, {int64_t(want.coords.size())});
  auto other = test::arena().tensor(DType::i32, {int64_t(std::max<size_t>(fine.size(), 1))});
  sparse::hash_lookup(rec, d.hash, d.coords, own);
  if (!fine.empty()) sparse::hash_lookup(rec, d.hash, tf, other);
  auto sub = sparse::submanifold_map(rec, test::arena(), d.coords, 2 * s, 3, 1, &d.hash);
  auto up = sparse::upsample_map(rec, test::arena(), d.coords, tf, s, &d.hash);
  rec.run();
  std::vector<int32_t> rows(want.coords.size()), found(fine.size(), -1);
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = int32_t(i);
  for (size_t i = 0; i < fine.size(); ++i) {
    const auto it = std::find(want.coords.begin(), want.coords.end(), fine[i]);
    if (it != want.coords.end()) found[i] = int32_t(it - want.coords.begin());
  }
  test::expect_equal(test::download<int32_t>(own), rows, what + ": output rows through the table");
  if (!fine.empty()) {
    auto got = test::download<int32_t>(other);
    got.resize(fine.size());
    test::expect_equal(got, found, what + ": fine inputs through the table");
  }
  test::expect_equal(test::download<int32_t>(sub.neighbors),
                     ref::kernel_map(want.coords, want.coords, 3, int32_t(2 * s)),
                     what + ": coarse K=3 map from the table");
  if (!fine.empty())
    test::expect_equal(test::download<int32_t>(up.neighbors), ref::upsample(want.coords, fine, s),
                       what + ": transposed map from the table");
}

// Every path of downsample_map: the parallel multi-dispatch one (fused_max = 0), the one-workgroup kernel
// (default for small inputs on CPU drivers) and its redo on the parallel path when the probe budget runs out.
sparse::Downsampling check_down(const std::vector<Coord>& c, uint32_t s, const std::string& what) {
  auto t = test::upload_coords(c);
  const auto want = ref::downsample(c, s);
  sparse::Downsampling d;
  const std::pair<const char*, sparse::DownsampleTuning> paths[] = {
      {" (multi-dispatch)", {0, sparse::kMaxFusedProbeBudget}},
      {" (one workgroup)", {}},
      {" (over the probe budget)", {sparse::kFusedDownMax, 1}}};
  for (const auto& [name, tuning] : paths) {
    const std::string path = what + name;
    gpu::Recorder rec(test::ctx());
    d = sparse::downsample_map(rec, test::arena(), t, s, tuning);
    EXPECT_EQ(d.stride, 2 * s);
    EXPECT_EQ(d.map.n_in, c.size());
    EXPECT_EQ(d.map.n_out, want.coords.size()) << path;
    EXPECT_EQ(d.map.volume, 8u);
    test::expect_equal(test::flat(test::download_coords(d.coords)), test::flat(want.coords), path + " coords");
    test::expect_equal(test::download<int32_t>(d.map.neighbors), want.neighbors, path + " map");
    // Only the one-workgroup kernel (CPU drivers) leaves a table; the parallel path and its redo do not
    // (with a budget of one probe, inputs of one voxel still finish in one workgroup).
    const bool fused = sparse::one_workgroup_downsampling(test::ctx().caps());
    if (tuning.fused_max == 0 || !fused || c.empty()) EXPECT_EQ(d.hash.capacity, 0u) << path;
    if (tuning.fused_max > 0 && tuning.fused_probe_budget > 1 && fused && !c.empty())
      EXPECT_GT(d.hash.capacity, 0u) << path;
    if (d.hash.capacity > 0) check_down_hash(d, c, want, s, path);
  }
  return d;
}

void check_up(const std::vector<Coord>& coarse, const std::vector<Coord>& fine, uint32_t s, const std::string& what) {
  auto tc = test::upload_coords(coarse);
  auto tf = test::upload_coords(fine);
  gpu::Recorder rec(test::ctx());
  auto m = sparse::upsample_map(rec, test::arena(), tc, tf, s);
  rec.run();
  EXPECT_EQ(m.n_in, coarse.size());
  EXPECT_EQ(m.n_out, fine.size()) << what << ": the target set is the given fine set";
  const auto got = test::download<int32_t>(m.neighbors);
  test::expect_equal(got, ref::upsample(coarse, fine, s), what);
  // The map promises at most one pair per row (the conv then writes each row once).
  EXPECT_TRUE(m.one_pair_per_row) << what;
  for (size_t o = 0; o < fine.size(); ++o)
    EXPECT_LE(std::count_if(got.begin() + o * 8, got.begin() + o * 8 + 8, [](int32_t v) { return v >= 0; }), 1) << what;
}

}  // namespace

TEST(KernelSparseKernelMap, SubmanifoldAllKernelsAndStrides) {
  uint32_t seed = 100;
  for (uint32_t s : {1u, 2u, 4u, 8u}) {
    // 1500 voxels in a 16³ box starting at -8 (about a third occupied: many neighbours present).
    const auto c = test::random_coords(1500, seed++, s, -8, 16);
    const std::string at = " s=" + std::to_string(s);
    check_submanifold(c, s, 3, 1, "K=3 d=1" + at);
    check_submanifold(c, s, 3, 3, "K=3 d=3" + at);
    if (s <= 2) check_submanifold(c, s, 5, 1, "K=5" + at);
  }
  auto t = test::upload_coords(test::random_coords(10, 1, 1, -3, 6));
  gpu::Recorder rec(test::ctx());
  auto id = sparse::submanifold_map(rec, test::arena(), t, 1, 1);
  EXPECT_TRUE(id.identity);
  EXPECT_EQ(id.volume, 1u);
  EXPECT_EQ(id.n_out, 10u);
}

TEST(KernelSparseKernelMap, DownsampleAllStrides) {
  uint32_t seed = 200;
  for (uint32_t s : {1u, 2u, 4u, 8u})
    check_down(test::random_coords(2000, seed++, s, -11, 23), s, "s=" + std::to_string(s));
}

// Row counts that leave the one-workgroup kernel's lanes uneven (its 8 lanes own ceil(n / 8) rows each, the
// last ones fewer or none): a lane that finishes early runs on under a dead mask while other lanes still
// iterate, so values that leave its loops wrongly (a load's, which reads 0 there) can show only here. 5003 rows are
// above kFusedClearMax: the host fills the table and neighbours instead of the kernel clearing them.
TEST(KernelSparseKernelMap, DownsampleUnevenLanes) {
  uint32_t seed = 250;
  for (auto [n, s] : {std::pair{1999u, 1u}, {1305u, 4u}, {37u, 2u}, {9u, 1u}, {5003u, 1u}})
    check_down(test::random_coords(n, seed++, s, -11, 23), s, "n=" + std::to_string(n) + " s=" + std::to_string(s));
}

TEST(KernelSparseKernelMap, UpsampleOntoGivenFineSet) {
  uint32_t seed = 300;
  for (uint32_t s : {1u, 2u, 4u, 8u}) {
    const auto fine = test::random_coords(1500, seed++, s, -9, 19);
    const auto coarse = ref::downsample(fine, s).coords;
    check_up(coarse, fine, s, "s=" + std::to_string(s));
    // A coarse set in another order and with holes: every fine voxel still has exactly its one source.
    std::vector<Coord> holes;
    for (size_t i = coarse.size(); i-- > 0;)
      if (i % 3) holes.push_back(coarse[i]);
    check_up(holes, fine, s, "holes s=" + std::to_string(s));
  }
}

TEST(KernelSparseKernelMap, EmptyAndSingleVoxel) {
  check_submanifold({}, 1, 3, 1, "empty K=3");
  check_submanifold({{-5, 7, -1}}, 1, 3, 1, "single K=3");
  check_submanifold({{-5, 7, -1}}, 2, 5, 1, "single K=5");
  check_down({}, 1, "empty down");
  check_down({{-5, 7, -1}}, 1, "single down");
  check_down({{-4, 8, -2}}, 2, "single down s=2");
  check_up({}, {{-5, 7, -1}}, 1, "no coarse");
  check_up({{-6, 6, -2}}, {}, 1, "no fine");
  check_up({{-6, 6, -2}}, {{-5, 7, -1}, {-6, 6, -2}, {-7, 6, -2}}, 1, "single coarse");
}

TEST(KernelSparseKernelMap, NearCoordinateRange) {
  const int32_t L = 1 << 20;
  for (uint32_t s : {1u, 8u}) {
    auto c = test::random_coords(400, 400 + s, s, L / int32_t(s) - 6, 12);
    const auto neg = test::random_coords(400, 410 + s, s, -L / int32_t(s) - 6, 12);
    c.insert(c.end(), neg.begin(), neg.end());
    check_submanifold(c, s, 3, 1, "K=3 near 2^20 s=" + std::to_string(s));
    check_down(c, s, "down near 2^20 s=" + std::to_string(s));
    check_up(ref::downsample(c, s).coords, c, s, "up near 2^20 s=" + std::to_string(s));
  }
}

TEST(KernelSparseKernelMap, RerunsAreBitIdentical) {
  const auto c = test::random_coords(3000, 500, 2, -15, 30);
  auto t = test::upload_coords(c);
  std::vector<int32_t> first_c, first_m;
  for (int run = 0; run < 2; ++run) {
    gpu::Recorder rec(test::ctx());
    auto d = sparse::downsample_map(rec, test::arena(), t, 2);
    auto cc = test::download<int32_t>(d.coords);
    auto mm = test::download<int32_t>(d.map.neighbors);
    if (run == 0) {
      first_c = cc;
      first_m = mm;
    } else {
      test::expect_equal(cc, first_c, "coords");
      test::expect_equal(mm, first_m, "map");
    }
  }
}

TEST(KernelSparseKernelMap, ArgumentErrorsAreClear) {
  auto t = test::arena().tensor(DType::i32, {10, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { sparse::submanifold_map(rec, test::arena(), t, 3, 3); }, "power of two");
  test::expect_error([&] { sparse::submanifold_map(rec, test::arena(), t, 1, 4); }, "odd K");
  test::expect_error([&] { sparse::downsample_map(rec, test::arena(), t, 6); }, "power of two");
  // A table over another coordinate set (here the first 5 rows of the same buffer) is refused.
  auto c = test::upload_coords(test::random_coords(10, 7, 1, -3, 6));
  const sparse::CoordHash other = sparse::hash_build(rec, test::arena().tensor(DType::i32, {5, 4}));
  test::expect_error([&] { sparse::submanifold_map(rec, test::arena(), c, 1, 3, 1, &other); },
                     "not over these coordinates");
  test::expect_error([&] { sparse::upsample_map(rec, test::arena(), c, c, 1, &other); }, "not over these coordinates");
}

TEST(KernelSparseKernelMap, TenThousandVoxelsK3Timed) {
  // A frame-sized level: 10k voxels, K = 3; prints the GPU time per dispatch of the map build.
  const auto c = test::random_coords(10000, 600, 1, -20, 40);
  auto t = test::upload_coords(c);
  for (int run = 0; run < 2; ++run) {  // the first run carries the JIT
    gpu::Recorder rec(test::ctx());
    rec.set_timing(true);
    auto m = sparse::submanifold_map(rec, test::arena(), t, 1, 3);
    rec.run();
    double us = 0;
    for (const auto& d : rec.timings()) us += d.gpu_us;
    if (run == 1) {
      std::printf("[ info ] submanifold_map 10k voxels K=3: %.0f us GPU over %zu dispatches\n", us,
                  rec.timings().size());
      test::expect_equal(test::download<int32_t>(m.neighbors), ref::kernel_map(c, c, 3, 1), "10k K=3");
    }
  }
}
