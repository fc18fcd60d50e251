// Voxelisation vs the std::map reference: random clouds around the origin (negative coordinates),
// duplicate points, x * 50.0f rounding, a single point, no points, coordinates near ±2^20, the range
// error and bit-identical reruns.
#include <cmath>
#include <cstring>

#include "esam/sparse/sparse_voxelize.h"
#include "kernel_expect.h"
#include "sparse_test_util.h"

using namespace esam;
using gpu::DType;

namespace {

struct Got {
  std::vector<int32_t> coords, point_voxel;
  std::vector<float> feats;
};

Got run(const std::vector<float>& pts, const std::vector<float>& feats, uint32_t C, float voxel) {
  const int64_t N = int64_t(pts.size() / 3);
  auto p = test::upload(DType::f32, {N, 3}, pts);
  auto f = test::upload(DType::f32, {N, int64_t(C)}, feats);
  gpu::Recorder rec(test::ctx());
  auto v = sparse::voxelize(rec, test::arena(), p, f, voxel);
  EXPECT_EQ(v.voxels.stride, 1u);
  EXPECT_EQ(v.voxels.channels(), C);
  Got g;
  g.coords = test::flat(test::download_coords(v.voxels.coords));
  g.feats = test::download<float>(v.voxels.feats);
  g.point_voxel = test::download<int32_t>(v.point_voxel);
  return g;
}

void check(const std::vector<float>& pts, uint32_t C, float voxel, uint32_t seed, const std::string& what) {
  const auto feats = test::random_floats(pts.size() / 3 * C, seed, 0.f, 1.f);
  const auto want = ref::voxelize(pts, feats, C, voxel);
  const Got got = run(pts, feats, C, voxel);
  test::expect_equal(got.coords, test::flat(want.coords), what + " coords");
  test::expect_equal(got.point_voxel, want.point_voxel, what + " point_voxel");
  test::expect_close(got.feats, want.feats, 1e-6, what + " feats");
}

}  // namespace

TEST(KernelSparseVoxelize, RandomCloudsMatchReference) {
  // 4000 points in a 1 m box around the origin at 2 cm: ~50³ cells, some shared, half negative.
  check(test::random_floats(4000 * 3, 10, -0.6f, 0.4f), 3, 0.02f, 11, "2cm C=3");
  // Dense: 6000 points in 10³ voxels (many points per voxel), C not a multiple of 4.
  check(test::random_floats(6000 * 3, 12, -0.1f, 0.1f), 5, 0.02f, 13, "dense C=5");
  check(test::random_floats(3001 * 3, 14, -3.f, 2.f), 8, 0.05f, 15, "5cm C=8");
}

TEST(KernelSparseVoxelize, DuplicatePointsAndSinglePoint) {
  std::vector<float> pts;
  for (int r = 0; r < 50; ++r) pts.insert(pts.end(), {-0.031f, 0.5f, -0.0001f, 0.013f, -0.02f, 0.0f});
  check(pts, 3, 0.02f, 20, "duplicates");
  check({-0.031f, 0.5f, -0.0001f}, 3, 0.02f, 21, "single");
  check({0.f, 0.f, 0.f}, 1, 0.02f, 22, "origin");
}

TEST(KernelSparseVoxelize, NoPoints) {
  const Got g = run({}, {}, 3, 0.02f);
  EXPECT_TRUE(g.coords.empty());
  EXPECT_TRUE(g.feats.empty());
  EXPECT_TRUE(g.point_voxel.empty());
}

TEST(KernelSparseVoxelize, MultiplyByReciprocalNotDivide) {
  // Points a few ulps around voxel boundaries k · 0.02 where floor(x * 50.0f) disagrees with a
  // division (float32 or float64): the reference multiplies in float32.
  std::vector<float> pts;
  for (int k = -300; k <= 300; ++k)
    for (int u = -3; u <= 3; ++u) {
      float x = float(k / 50.0);
      for (int j = 0; j < std::abs(u); ++j) x = std::nextafter(x, u > 0 ? 1e9f : -1e9f);
      const float mul = std::floor(x * 50.0f);
      if (mul != std::floor(x / 0.02f) || mul != float(std::floor(double(x) / 0.02))) pts.insert(pts.end(), {x, -x, x});
    }
  ASSERT_GT(pts.size(), 30u);
  check(pts, 3, 0.02f, 31, "rounding");
}

TEST(KernelSparseVoxelize, NearCoordinateRange) {
  const float L = float(1 << 20);
  check({L - 0.5f, -L + 0.25f, 0.f, -L, L, -0.5f, L - 1.5f, -L, L - 0.75f}, 2, 1.0f, 40, "near 2^20");
  auto p = test::upload(DType::f32, {2, 3}, std::vector<float>{0.f, 0.f, 0.f, 0.f, L + 1.f, 0.f});
  auto bad = test::upload(DType::f32, {1, 3}, std::vector<float>{NAN, 0.f, 0.f});
  auto f = test::upload(DType::f32, {2, 1}, std::vector<float>{1.f, 2.f});
  auto f1 = test::upload(DType::f32, {1, 1}, std::vector<float>{1.f});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { sparse::voxelize(rec, test::arena(), p, f, 1.0f); }, "outside the supported voxel range");
  test::expect_error([&] { sparse::voxelize(rec, test::arena(), bad, f1, 1.0f); }, "outside the supported voxel range");
  test::expect_error([&] { sparse::voxelize(rec, test::arena(), p, f1, 1.0f); }, "one row per point");
  test::expect_error([&] { sparse::voxelize(rec, test::arena(), p, f, 0.0f); }, "voxel_size");
}

TEST(KernelSparseVoxelize, RerunsAreBitIdentical) {
  const auto pts = test::random_floats(5000 * 3, 50, -0.3f, 0.3f);
  const auto feats = test::random_floats(5000 * 4, 51, 0.f, 1.f);
  const Got a = run(pts, feats, 4, 0.02f), b = run(pts, feats, 4, 0.02f);
  test::expect_equal(a.coords, b.coords, "coords");
  test::expect_equal(a.point_voxel, b.point_voxel, "point_voxel");
  test::expect_equal(a.feats, b.feats, "feats");
}

TEST(KernelSparseVoxelize, FrameSizedTimed) {
  // 20k points (one ESAM frame) at 2 cm, RGB features; prints the GPU time of the whole voxelisation.
  const auto pts = test::random_floats(20000 * 3, 60, -1.f, 1.f);
  const auto feats = test::random_floats(20000 * 3, 61, 0.f, 1.f);
  auto p = test::upload(DType::f32, {20000, 3}, pts);
  auto f = test::upload(DType::f32, {20000, 3}, feats);
  for (int run = 0; run < 2; ++run) {
    gpu::Recorder rec(test::ctx());
    rec.set_timing(true);
    auto v = sparse::voxelize(rec, test::arena(), p, f, 0.02f);
    double us = 0;
    for (const auto& d : rec.timings()) us += d.gpu_us;
    if (run == 1) {
      std::printf("[ info ] voxelize 20k points -> %u voxels: %.0f us GPU over %zu dispatches\n", v.voxels.size(), us,
                  rec.timings().size());
      const auto want = ref::voxelize(pts, feats, 3, 0.02f);
      test::expect_equal(test::flat(test::download_coords(v.voxels.coords)), test::flat(want.coords), "coords");
    }
  }
}
