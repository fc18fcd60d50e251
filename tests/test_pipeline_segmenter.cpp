// The built-in depth-aware graph segmenter: segments never cross a depth edge (while colour alone would
// cross it), pixels without depth and small parts are in no mask, masks are disjoint, runs repeat exactly.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "kernel_expect.h"
#include "pipeline/segmenter.h"
#include "test_pipeline_util.h"

using namespace esam;

namespace {

constexpr int kW = 64, kH = 48;

// One uniform colour with ±3 noise everywhere; depth 1.0 m left of column 32, 2.0 m right of it (±5 mm
// noise), and a 6×4 hole without depth.
io::RgbdImages step_scene(uint64_t seed) {
  test::SplitMix rng(seed);
  io::RgbdImages img;
  img.width = kW, img.height = kH;
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      const bool hole = u >= 10 && u < 16 && v >= 20 && v < 24;
      img.depth.push_back(hole ? 0 : uint16_t((u < 32 ? 1000 : 2000) + int(rng.below(11)) - 5));
      for (int c = 0; c < 3; ++c) img.rgb.push_back(uint8_t(120 + 40 * c + int(rng.below(7)) - 3));
    }
  return img;
}

// Number of masks holding pixels on both sides of column 32.
int masks_crossing(const pipeline::MaskSet& set) {
  int crossing = 0;
  for (const cv::Mat& m : set.masks) {
    const bool left = cv::countNonZero(m(cv::Rect(0, 0, 32, kH))) > 0;
    const bool right = cv::countNonZero(m(cv::Rect(32, 0, kW - 32, kH))) > 0;
    crossing += left && right;
  }
  return crossing;
}

}  // namespace

TEST(PipelineSegmenter, DoesNotCrossADepthEdge) {
  const io::RgbdImages img = step_scene(1);
  for (int max_width : {0, 40, 17}) {  // full resolution, and colour segmentation on shrunk images
    pipeline::SegmenterOptions o;
    o.max_width = max_width;
    const pipeline::MaskSet set = pipeline::segment_rgbd(img, 1e-3, o);
    ASSERT_GE(set.masks.size(), 2u) << max_width;
    EXPECT_EQ(set.width, kW);
    EXPECT_EQ(set.height, kH);
    EXPECT_EQ(masks_crossing(set), 0) << max_width;
    // Colour alone (no depth cut) puts the uniform image into segments that do cross: the test can fail.
    o.depth_jump_m = 1e9;
    EXPECT_GT(masks_crossing(pipeline::segment_rgbd(img, 1e-3, o)), 0) << max_width;
  }
}

TEST(PipelineSegmenter, DisjointMasksWithDepthAndNoSmallParts) {
  const io::RgbdImages img = step_scene(2);
  pipeline::SegmenterOptions o;
  o.min_pixels = 50;
  const pipeline::MaskSet set = pipeline::segment_rgbd(img, 1e-3, o);
  cv::Mat cover = cv::Mat::zeros(kH, kW, CV_32S);
  for (const cv::Mat& m : set.masks) {
    ASSERT_EQ(m.type(), CV_8UC1);
    EXPECT_GE(cv::countNonZero(m), 50);
    cv::Mat one;
    cv::Mat inside = m != 0;
    inside.convertTo(one, CV_32S, 1.0 / 255.0);
    cover += one;
  }
  double lo, hi;
  cv::minMaxLoc(cover, &lo, &hi);
  EXPECT_LE(hi, 1.0);  // disjoint
  for (int v = 20; v < 24; ++v)
    for (int u = 10; u < 16; ++u) EXPECT_EQ(cover.at<int32_t>(v, u), 0) << "hole pixel " << u << "," << v;
  // A huge minimum drops everything.
  o.min_pixels = kW * kH + 1;
  EXPECT_TRUE(pipeline::segment_rgbd(img, 1e-3, o).masks.empty());
}

TEST(PipelineSegmenter, ColourEdgesAndDeterminism) {
  // Two colours side by side at the same depth: segments follow the colour edge at row 24.
  io::RgbdImages img = step_scene(3);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) {
      img.depth[size_t(v * kW + u)] = 1500;
      if (v >= 24) img.rgb[size_t(3 * (v * kW + u))] = 250;
    }
  const auto a = pipeline::segment_rgbd(img, 1e-3), b = pipeline::segment_rgbd(img, 1e-3);
  ASSERT_EQ(a.masks.size(), b.masks.size());
  ASSERT_GE(a.masks.size(), 2u);
  for (size_t k = 0; k < a.masks.size(); ++k) {
    EXPECT_EQ(cv::countNonZero(a.masks[k] != b.masks[k]), 0) << "mask " << k;
    const bool top = cv::countNonZero(a.masks[k](cv::Rect(0, 0, kW, 24))) > 0;
    const bool bottom = cv::countNonZero(a.masks[k](cv::Rect(0, 24, kW, kH - 24))) > 0;
    EXPECT_FALSE(top && bottom) << "mask " << k << " crosses the colour edge";
  }
  io::RgbdImages bad = img;
  bad.depth.pop_back();
  test::expect_error([&] { pipeline::segment_rgbd(bad, 1e-3); }, "do not match the image size");
}
