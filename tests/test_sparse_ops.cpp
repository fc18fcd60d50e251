// Sparse adapter ops vs std::map references: channel concat, union with max / add (order: a, then
// b's new voxels), inclusive box selection (order kept), global mean, exact lookup at query
// coordinates (zeros where absent) and slicing to points; empty inputs and negative coordinates.
#include <map>

#include "esam/sparse/sparse_ops.h"
#include "esam/sparse/sparse_voxelize.h"
#include "kernel_expect.h"
#include "sparse_test_util.h"

using namespace esam;
using gpu::DType;
using ref::Coord;

namespace {

struct Host {
  std::vector<Coord> coords;
  std::vector<float> feats;
  uint32_t C = 0;
};

Host random_tensor(size_t n, uint32_t C, uint32_t seed, int32_t lo, int32_t span) {
  return {test::random_coords(n, seed, 1, lo, span), test::random_floats(n * C, seed + 7, -2.f, 2.f), C};
}

sparse::SparseTensor to_gpu(const Host& h) {
  sparse::SparseTensor t;
  t.coords = test::upload_coords(h.coords);
  t.feats = test::upload(DType::f32, {int64_t(h.coords.size()), int64_t(h.C)}, h.feats);
  return t;
}

void expect_tensor(const sparse::SparseTensor& got, const std::vector<Coord>& coords, const std::vector<double>& feats,
                   const std::string& what) {
  test::expect_equal(test::flat(test::download_coords(got.coords)), test::flat(coords), what + " coords");
  test::expect_close(test::download<float>(got.feats), feats, 1e-6, what + " feats");
}

void check_union(const Host& a, const Host& b, bool add, const std::string& what) {
  std::map<Coord, size_t> in_a;
  for (size_t i = 0; i < a.coords.size(); ++i) in_a[a.coords[i]] = i;
  std::map<Coord, size_t> in_b;
  for (size_t i = 0; i < b.coords.size(); ++i) in_b[b.coords[i]] = i;
  std::vector<Coord> coords;
  std::vector<double> feats;
  for (size_t i = 0; i < a.coords.size(); ++i) {
    coords.push_back(a.coords[i]);
    auto it = in_b.find(a.coords[i]);
    for (uint32_t c = 0; c < a.C; ++c) {
      const double x = a.feats[i * a.C + c];
      if (it == in_b.end()) {
        feats.push_back(add ? x + 0.0 : x);
      } else {
        const double y = b.feats[it->second * a.C + c];
        feats.push_back(add ? double(float(x + y)) : std::max(x, y));
      }
    }
  }
  for (size_t j = 0; j < b.coords.size(); ++j)
    if (!in_a.count(b.coords[j])) {
      coords.push_back(b.coords[j]);
      for (uint32_t c = 0; c < a.C; ++c) feats.push_back(b.feats[j * a.C + c]);
    }
  gpu::Recorder rec(test::ctx());
  auto ta = to_gpu(a), tb = to_gpu(b);
  auto u = add ? sparse::union_add(rec, test::arena(), ta, tb) : sparse::union_max(rec, test::arena(), ta, tb);
  expect_tensor(u, coords, feats, what);
}

}  // namespace

TEST(KernelSparseOps, ConcatChannels) {
  // 5 + 3 channels take the scalar kernel, 8 + 12 the whole-texel one.
  const uint32_t V = 777;
  for (auto [Ca, Cb] : {std::pair<uint32_t, uint32_t>{5, 3}, {8, 12}}) {
    const auto a = test::random_floats(V * Ca, 1), b = test::random_floats(V * Cb, 2);
    std::vector<double> want;
    for (uint32_t v = 0; v < V; ++v) {
      for (uint32_t c = 0; c < Ca; ++c) want.push_back(a[v * Ca + c]);
      for (uint32_t c = 0; c < Cb; ++c) want.push_back(b[v * Cb + c]);
    }
    auto ta = test::upload(DType::f32, {V, Ca}, a), tb = test::upload(DType::f32, {V, Cb}, b);
    gpu::Recorder rec(test::ctx());
    auto out = sparse::concat_channels(rec, test::arena(), ta, tb);
    rec.run();
    EXPECT_EQ(out.shape, (gpu::Shape{V, Ca + Cb}));
    test::expect_close(test::download<float>(out), want, 0, "concat " + std::to_string(Ca) + "+" + std::to_string(Cb));
  }
}

TEST(KernelSparseOps, UnionMaxAndAdd) {
  // Two overlapping random sets around the origin (about half of b's voxels are in a).
  const Host a = random_tensor(1200, 5, 10, -8, 14), b = random_tensor(900, 5, 11, -6, 14);
  check_union(a, b, false, "max");
  check_union(a, b, true, "add");
  check_union(b, a, true, "add swapped");
  const Host e{{}, {}, 5};
  check_union(a, e, false, "b empty");
  check_union(e, b, true, "a empty");
  check_union(a, a, false, "same set");
}

TEST(KernelSparseOps, SelectBoxKeepsOrder) {
  const Host t = random_tensor(2000, 3, 20, -10, 20);
  for (auto [lo, hi] : {std::pair{std::array<int32_t, 3>{-4, -3, -5}, std::array<int32_t, 3>{2, 5, 0}},
                        std::pair{std::array<int32_t, 3>{-10, -10, -10}, std::array<int32_t, 3>{9, 9, 9}},
                        std::pair{std::array<int32_t, 3>{1, 1, 1}, std::array<int32_t, 3>{0, 5, 5}},
                        std::pair{std::array<int32_t, 3>{3, 3, 3}, std::array<int32_t, 3>{3, 3, 3}}}) {
    std::vector<Coord> coords;
    std::vector<double> feats;
    for (size_t i = 0; i < t.coords.size(); ++i) {
      bool in = true;
      for (int d = 0; d < 3; ++d) in = in && t.coords[i][d] >= lo[d] && t.coords[i][d] <= hi[d];
      if (!in) continue;
      coords.push_back(t.coords[i]);
      for (uint32_t c = 0; c < 3; ++c) feats.push_back(t.feats[i * 3 + c]);
    }
    gpu::Recorder rec(test::ctx());
    auto s = sparse::select_box(rec, test::arena(), to_gpu(t), lo, hi);
    expect_tensor(s, coords, feats, "box");
  }
}

TEST(KernelSparseOps, MeanFeatures) {
  const Host t = random_tensor(3001, 6, 30, -10, 20);
  std::vector<double> want(6, 0.0);
  for (size_t i = 0; i < t.coords.size(); ++i)
    for (int c = 0; c < 6; ++c) want[c] += t.feats[i * 6 + c] / double(t.coords.size());
  gpu::Recorder rec(test::ctx());
  auto m = sparse::mean_features(rec, test::arena(), to_gpu(t));
  auto z = sparse::mean_features(rec, test::arena(), to_gpu(Host{{}, {}, 6}));
  rec.run();
  EXPECT_EQ(m.shape, (gpu::Shape{1, 6}));
  test::expect_close(test::download<float>(m), want, 1e-6, "mean");
  test::expect_equal(test::download<float>(z), std::vector<float>(6, 0.f), "empty mean");
}

TEST(KernelSparseOps, FeaturesAtQueries) {
  const Host t = random_tensor(1500, 4, 40, -8, 16);
  const auto queries = test::random_coords(1000, 41, 1, -9, 18);
  std::map<Coord, size_t> index;
  for (size_t i = 0; i < t.coords.size(); ++i) index[t.coords[i]] = i;
  std::vector<double> want;
  size_t hits = 0;
  for (const auto& q : queries) {
    auto it = index.find(q);
    hits += it != index.end();
    for (int c = 0; c < 4; ++c) want.push_back(it == index.end() ? 0.0 : t.feats[it->second * 4 + c]);
  }
  EXPECT_GT(hits, 100u);
  gpu::Recorder rec(test::ctx());
  auto out = sparse::features_at(rec, test::arena(), to_gpu(t), test::upload_coords(queries));
  auto none = sparse::features_at(rec, test::arena(), to_gpu(Host{{}, {}, 4}), test::upload_coords(queries));
  rec.run();
  test::expect_close(test::download<float>(out), want, 0, "features_at");
  test::expect_equal(test::download<float>(none), std::vector<float>(queries.size() * 4, 0.f), "empty tensor");
}

TEST(KernelSparseOps, SliceVoxelFeaturesToPoints) {
  const auto pts = test::random_floats(3000 * 3, 50, -0.2f, 0.2f);
  const auto f = test::random_floats(3000 * 4, 51, 0.f, 1.f);
  const auto want = ref::voxelize(pts, f, 4, 0.02f);
  gpu::Recorder rec(test::ctx());
  auto v = sparse::voxelize(rec, test::arena(), test::upload(DType::f32, {3000, 3}, pts),
                            test::upload(DType::f32, {3000, 4}, f), 0.02f);
  auto sliced = sparse::slice_to_points(rec, test::arena(), v.voxels.feats, v.point_voxel);
  rec.run();
  std::vector<double> per_point;
  for (int32_t vox : want.point_voxel)
    for (int c = 0; c < 4; ++c) per_point.push_back(want.feats[size_t(vox) * 4 + c]);
  test::expect_close(test::download<float>(sliced), per_point, 1e-6, "slice");
}
