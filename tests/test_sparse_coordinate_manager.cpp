// The coordinate manager builds each kernel map once per (coordinate set, K, dilation, stride), and each
// coordinate set's hash table once (a down-sampling hands over the table of its output where it has one).
#include <algorithm>

#include "esam/sparse/coordinate_manager.h"
#include "harness.h"

using namespace esam;

TEST(KernelSparseCoordinateManager, BuildsEachMapOnceAndReusesIt) {
  // A 4x3x2 block of voxels at stride 2 (coordinates are multiples of the stride, some negative).
  std::vector<int32_t> c;
  for (int z = 0; z < 2; ++z)
    for (int y = 0; y < 3; ++y)
      for (int x = 0; x < 4; ++x) c.insert(c.end(), {2 * x - 4, 2 * y, -2 * z, 0});
  auto coords = test::upload(gpu::DType::i32, {24, 4}, c);
  gpu::Recorder rec(test::ctx());
  sparse::CoordinateManager cm(test::ctx());
  const auto& a = cm.submanifold(rec, coords, 2, 3, 1);
  const auto& b = cm.submanifold(rec, coords, 2, 3, 1);
  EXPECT_EQ(&a, &b);
  EXPECT_EQ(cm.maps_built(), 1u);
  EXPECT_EQ(cm.cache_hits(), 1u);
  const auto& d3 = cm.submanifold(rec, coords, 2, 3, 3);
  EXPECT_NE(&a, &d3);
  const auto& k5 = cm.submanifold(rec, coords, 2, 5, 1);
  EXPECT_EQ(k5.volume, 125u);
  EXPECT_EQ(cm.maps_built(), 3u);
  const auto& down1 = cm.downsample(rec, coords, 2);
  const auto& down2 = cm.downsample(rec, coords, 2);
  EXPECT_EQ(&down1, &down2);
  EXPECT_EQ(down1.stride, 4u);
  const auto& up = cm.upsample(rec, down1.coords, coords, 2);
  EXPECT_EQ(up.n_out, 24u);
  EXPECT_EQ(&up, &cm.upsample(rec, down1.coords, coords, 2));
  EXPECT_EQ(cm.maps_built(), 5u);
  EXPECT_EQ(cm.cache_hits(), 3u);
  // One table for `coords` (the K = 3 maps of both dilations and the K = 5 map); the up-sampling looks up
  // down1.coords, whose table the one-workgroup down-sampling (CPU drivers) left, as does a map on that set.
  const bool handed_over = down1.hash.capacity > 0;
  EXPECT_EQ(handed_over, sparse::one_workgroup_downsampling(test::ctx().caps()));
  EXPECT_EQ(cm.hashes_built(), handed_over ? 1u : 2u);
  const auto& coarse3 = cm.submanifold(rec, down1.coords, 4, 3, 1);
  EXPECT_EQ(cm.hashes_built(), handed_over ? 1u : 2u);
  EXPECT_EQ(&cm.hash(rec, coords), &cm.hash(rec, coords));
  cm.submanifold(rec, coords, 2, 1);  // the identity map looks nothing up
  EXPECT_EQ(cm.hashes_built(), handed_over ? 1u : 2u);
  rec.run();
  // 24 fine voxels -> a 2x2x2 coarse block at stride 4: each coarse voxel sees all 8 (itself included).
  ASSERT_EQ(coarse3.n_out, 8u);
  std::vector<int32_t> cn(size_t(coarse3.n_out) * 27);
  test::ctx().download(coarse3.neighbors, cn.data(), cn.size() * 4);
  for (uint32_t o = 0; o < 8; ++o)
    EXPECT_EQ(std::count_if(cn.begin() + o * 27, cn.begin() + o * 27 + 27, [](int32_t v) { return v >= 0; }), 8) << o;
  // The K=3 map of the centre voxel (x=-2, y=2, z=0 -> row 1 + 4 = 5) sees its 3x3x3 neighbourhood
  // within the block: x∈{-4,-2,0}, y∈{0,2,4}, z∈{0,-2}; the k = 13 entry is itself.
  std::vector<int32_t> nb(size_t(a.n_out) * a.volume);
  test::ctx().download(a.neighbors, nb.data(), nb.size() * 4);
  EXPECT_EQ(nb[5 * 27 + 13], 5);
  int present = 0;
  for (int k = 0; k < 27; ++k) present += nb[5 * 27 + k] >= 0;
  EXPECT_EQ(present, 3 * 3 * 2);
  cm.reset();
  cm.submanifold(rec, coords, 2, 3, 1);
  EXPECT_EQ(cm.maps_built(), 8u);
  EXPECT_EQ(cm.hashes_built(), handed_over ? 2u : 3u);  // reset forgets the tables too
  rec.run();
}
