// Superpoints (docs/inference.md §2.1) against references written from the definitions: painting
// order on overlapping masks, order-preserving compaction, k-means (determinism, recovery of separated
// clusters, the cluster-count rules) and the whole per-frame recipe.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include <opencv2/core.hpp>

#include "kernel_expect.h"
#include "pipeline/superpoints.h"
#include "test_pipeline_util.h"

using namespace esam;
using esam::test::error_of;

namespace {

constexpr int kW = 23, kH = 17;

// Random rectangles; every third one repeats the previous one's area (a tie) at another place.
pipeline::MaskSet random_masks(int count, uint64_t seed) {
  test::SplitMix rng(seed);
  pipeline::MaskSet set{kW, kH, {}};
  int last_w = 3, last_h = 3;
  for (int k = 0; k < count; ++k) {
    int w = 1 + int(rng.below(kW - 1)), h = 1 + int(rng.below(kH - 1));
    if (k % 3 == 2) w = last_w, h = last_h;
    const int x = int(rng.below(uint64_t(kW - w + 1))), y = int(rng.below(uint64_t(kH - h + 1)));
    cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
    m(cv::Rect(x, y, w, h)) = 255;
    set.masks.push_back(m);
    last_w = w, last_h = h;
  }
  return set;
}

// Reference painting: a pixel takes the smallest mask containing it (of equal areas the later one,
// as painting in stable descending-area order makes it), and the id is that mask's rank in the order.
std::vector<int32_t> reference_paint(const pipeline::MaskSet& set) {
  const size_t n = set.masks.size();
  std::vector<int> area(n);
  for (size_t i = 0; i < n; ++i) area[i] = cv::countNonZero(set.masks[i]);
  auto rank = [&](size_t i) {
    int32_t r = 0;
    for (size_t j = 0; j < n; ++j) r += area[j] > area[i] || (area[j] == area[i] && j < i);
    return r;
  };
  std::vector<int32_t> ids(size_t(kW * kH), -1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      long best = -1;
      for (size_t i = 0; i < n; ++i)
        if (set.masks[i].at<uint8_t>(v, u) && (best < 0 || area[i] <= area[size_t(best)])) best = long(i);
      if (best >= 0) ids[size_t(v * kW + u)] = rank(size_t(best));
    }
  return ids;
}

std::vector<int32_t> reference_compact(const std::vector<int64_t>& ids) {
  std::set<int64_t> distinct(ids.begin(), ids.end());
  std::map<int64_t, int32_t> rank;
  for (int64_t id : distinct) rank.emplace(id, int32_t(rank.size()));
  std::vector<int32_t> out;
  for (int64_t id : ids) out.push_back(rank[id]);
  return out;
}

// `clusters` tight blobs of `per` points, far apart in xyz and colour; truth[i] = blob of point i.
io::PointCloud blobs(int clusters, int per, uint64_t seed, std::vector<int>& truth) {
  test::SplitMix rng(seed);
  io::PointCloud pc;
  truth.clear();
  for (int i = 0; i < clusters * per; ++i) {
    const int c = i % clusters;  // interleaved, every blob populated
    truth.push_back(c);
    for (int d = 0; d < 3; ++d) pc.xyz.push_back(float(3.0 * c + 0.5 * d + rng.uniform(-0.02, 0.02)));
    for (int d = 0; d < 3; ++d) pc.rgb.push_back(float(10 * c + rng.uniform(0, 2)));
  }
  return pc;
}

// True when labels and truth induce the same partition.
bool same_partition(const std::vector<int32_t>& labels, const std::vector<int>& truth) {
  std::map<int32_t, int> a;
  std::map<int, int32_t> b;
  for (size_t i = 0; i < labels.size(); ++i) {
    if (a.emplace(labels[i], truth[i]).first->second != truth[i]) return false;
    if (b.emplace(truth[i], labels[i]).first->second != labels[i]) return false;
  }
  return true;
}

}  // namespace

TEST(PipelineSuperpoints, PaintingSmallerMasksWin) {
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    const auto set = random_masks(int(2 + 3 * seed), seed);
    test::expect_equal(pipeline::paint_masks(set), reference_paint(set), "seed " + std::to_string(seed));
  }
  // Hand case: a 10×10 mask given after the 3×3 mask nested in it: the big one is id 0 (largest first),
  // the small one id 1 and it wins inside.
  pipeline::MaskSet nested{kW, kH, {cv::Mat::zeros(kH, kW, CV_8UC1), cv::Mat::zeros(kH, kW, CV_8UC1)}};
  nested.masks[0](cv::Rect(4, 4, 3, 3)) = 255;
  nested.masks[1](cv::Rect(2, 2, 10, 10)) = 255;
  const auto ids = pipeline::paint_masks(nested);
  EXPECT_EQ(ids[size_t(5 * kW + 5)], 1);
  EXPECT_EQ(ids[size_t(2 * kW + 2)], 0);
  EXPECT_EQ(ids[0], -1);
  pipeline::MaskSet wrong{kW, kH, {cv::Mat::zeros(kH, kW + 1, CV_8UC1)}};
  EXPECT_NE(error_of([&] { pipeline::paint_masks(wrong); }).find("mask 0 is not an 8-bit 23x17 image"),
            std::string::npos);
}

TEST(PipelineSuperpoints, CompactionPreservesOrder) {
  test::SplitMix rng(4);
  std::vector<int64_t> ids;
  for (int i = 0; i < 517; ++i) ids.push_back(int64_t(rng.below(40)) * 1000003 - 7000000);  // gaps, negatives
  std::vector<int32_t> out;
  const int32_t m = pipeline::compact_ids(ids, out);
  test::expect_equal(out, reference_compact(ids));
  EXPECT_EQ(m, int32_t(std::set<int64_t>(ids.begin(), ids.end()).size()));
  std::vector<int32_t> none;
  EXPECT_EQ(pipeline::compact_ids({}, none), 0);
}

TEST(PipelineSuperpoints, KmeansSeededAndRecoversSeparatedClusters) {
  std::vector<int> truth;
  const io::PointCloud pc = blobs(20, 12, 8, truth);
  const auto a = pipeline::kmeans_labels(pc.xyz, pc.rgb, 20, 10, 42);
  const auto b = pipeline::kmeans_labels(pc.xyz, pc.rgb, 20, 10, 42);
  test::expect_equal(a, b, "same seed");
  EXPECT_TRUE(same_partition(a, truth));
  // OpenCV's thread count does not change the result (noisy points where the partition is not obvious).
  test::SplitMix rng(3);
  std::vector<float> xyz, rgb;
  for (int i = 0; i < 900; ++i)
    for (int d = 0; d < 3; ++d) xyz.push_back(float(rng.uniform(-2, 2))), rgb.push_back(float(rng.below(256)));
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  const auto one = pipeline::kmeans_labels(xyz, rgb, 20, 3, 11);
  cv::setNumThreads(4);
  const auto four = pipeline::kmeans_labels(xyz, rgb, 20, 3, 11);
  cv::setNumThreads(threads);
  test::expect_equal(one, four, "1 vs 4 OpenCV threads");
  EXPECT_NE(one, pipeline::kmeans_labels(xyz, rgb, 20, 3, 12));  // and the seed matters
  for (int32_t l : a) EXPECT_TRUE(l >= 0 && l < 20);
  // The caller's OpenCV RNG is left as it was.
  cv::theRNG().state = 12345;
  pipeline::kmeans_labels(pc.xyz, pc.rgb, 3, 2, 7);
  EXPECT_EQ(cv::theRNG().state, 12345u);
  // k is clamped to the number of points.
  const auto few = pipeline::kmeans_labels({0, 0, 0, 5, 5, 5}, {1, 1, 1, 9, 9, 9}, 8, 10, 1);
  ASSERT_EQ(few.size(), 2u);
  EXPECT_NE(few[0], few[1]);
}

TEST(PipelineSuperpoints, ClusterCountRules) {
  std::vector<int> truth;
  io::PointCloud pc = blobs(20, 6, 9, truth);
  const size_t n = pc.size();
  pipeline::SuperpointOptions esam_e;  // 20 clusters, small-count rule
  // Points 0..n-20 belong to masks 0..2 (given as sparse group ids 2, 5, 9); the last 19 are unmasked.
  std::vector<int32_t> groups(n);
  const int32_t sparse[3] = {2, 5, 9};
  for (size_t i = 0; i < n; ++i) groups[i] = i + 19 >= n ? -1 : sparse[i % 3];
  std::vector<int32_t> sp;
  EXPECT_EQ(pipeline::superpoints_from_groups(groups, pc, esam_e, sp), 4);  // 3 masks + one id for 19 points
  for (size_t i = 0; i < n; ++i) EXPECT_EQ(sp[i], i + 19 >= n ? 3 : int32_t(i % 3)) << "point " << i;

  // 20 unmasked points: k-means with 20 clusters, numbered after the masks.
  groups[n - 20] = -1;
  EXPECT_EQ(pipeline::superpoints_from_groups(groups, pc, esam_e, sp), 3 + 20);
  // All unmasked: superpoints are exactly the k-means clusters (compacted), i.e. the 20 blobs.
  std::vector<int32_t> unmasked(n, -1);
  const int32_t m = pipeline::superpoints_from_groups(unmasked, pc, esam_e, sp);
  EXPECT_EQ(m, 20);
  EXPECT_TRUE(same_partition(sp, truth));

  // ESAM (SAM): 8 clusters and no small-count rule, so 19 unmasked points still get 8 clusters.
  const pipeline::SuperpointOptions sam = pipeline::esam_sam_superpoints();
  EXPECT_EQ(sam.kmeans_clusters, 8);
  for (size_t i = 0; i + 19 < n; ++i) groups[i] = 0;
  for (size_t i = n - 19; i < n; ++i) groups[i] = -1;
  groups[n - 20] = 0;
  EXPECT_EQ(pipeline::superpoints_from_groups(groups, pc, sam, sp), 1 + 8);
  std::set<int32_t> kmeans_ids(sp.end() - 19, sp.end());
  EXPECT_EQ(kmeans_ids.size(), 8u);
  EXPECT_EQ(*kmeans_ids.begin(), 1);  // after the mask superpoint
  // No unmasked points: no k-means at all.
  std::vector<int32_t> all_masked(n, 6);
  EXPECT_EQ(pipeline::superpoints_from_groups(all_masked, pc, esam_e, sp), 1);
  EXPECT_NE(error_of([&] {
              pipeline::superpoints_from_groups({1, 2}, pc, esam_e, sp);
            }).find("2 group ids for"),
            std::string::npos);
}

TEST(PipelineSuperpoints, FrameRecipeFromPixels) {
  auto set = random_masks(9, 31);
  for (cv::Mat& m : set.masks) m(cv::Rect(15, 10, 8, 7)) = 0;  // a corner no mask covers
  const auto painted = reference_paint(set);
  test::SplitMix rng(77);
  io::PointCloud pc;
  for (int i = 0; i < 400; ++i) {
    pc.pixel.push_back(int32_t(rng.below(kW * kH)));
    for (int d = 0; d < 3; ++d) pc.xyz.push_back(float(rng.uniform(-2, 2))), pc.rgb.push_back(float(rng.below(256)));
  }
  pipeline::SuperpointOptions o;
  o.seed = 5;
  std::vector<int32_t> sp, again;
  const int32_t m = pipeline::frame_superpoints(set, pc, o, sp);
  EXPECT_EQ(pipeline::frame_superpoints(set, pc, o, again), m);
  test::expect_equal(sp, again, "deterministic");
  // Masked points: the compaction of their pixel's painted id; unmasked ones come after all of them.
  std::vector<int64_t> masked_ids;
  for (int32_t p : pc.pixel)
    if (painted[size_t(p)] >= 0) masked_ids.push_back(painted[size_t(p)]);
  const auto want = reference_compact(masked_ids);
  const int32_t num_masked = int32_t(std::set<int64_t>(masked_ids.begin(), masked_ids.end()).size());
  size_t j = 0, unmasked = 0;
  for (size_t i = 0; i < pc.size(); ++i) {
    if (painted[size_t(pc.pixel[i])] >= 0) {
      EXPECT_EQ(sp[i], want[j++]) << "point " << i;
    } else {
      EXPECT_GE(sp[i], num_masked) << "point " << i;
      ++unmasked;
    }
  }
  ASSERT_GE(unmasked, 20u);
  EXPECT_EQ(m, num_masked + 20);
  std::set<int32_t> used(sp.begin(), sp.end());
  EXPECT_EQ(int32_t(used.size()), m);  // contiguous 0..M−1
  EXPECT_EQ(*used.rbegin(), m - 1);

  pc.pixel[3] = kW * kH;
  EXPECT_NE(error_of([&] { pipeline::frame_superpoints(set, pc, o, sp); }).find("outside the 23x17 masks"),
            std::string::npos);
  pc.pixel.clear();
  EXPECT_NE(error_of([&] { pipeline::frame_superpoints(set, pc, o, sp); }).find("no pixel indices"), std::string::npos);
}
