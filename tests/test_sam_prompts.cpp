// Prompt placement for SAM's automatic mask generator (host/sam/prompt_points.h): SAM's point grid and
// one prompt per segment at its most interior pixel. CPU only.
#include <gtest/gtest.h>

#include "esam/error.h"
#include "sam/prompt_points.h"

namespace {

using namespace esam::sam;

TEST(SamPrompts, GridAsBuildPointGrid) {
  const auto g = build_point_grid(2);
  ASSERT_EQ(g.size(), 4u);
  // Row by row: y outer, x inner.
  EXPECT_EQ(g[0], cv::Point2f(0.25f, 0.25f));
  EXPECT_EQ(g[1], cv::Point2f(0.75f, 0.25f));
  EXPECT_EQ(g[2], cv::Point2f(0.25f, 0.75f));
  EXPECT_EQ(g[3], cv::Point2f(0.75f, 0.75f));
  const auto p = grid_prompts(4, 640, 480);
  ASSERT_EQ(p.size(), 16u);
  EXPECT_FLOAT_EQ(p[0].x, 80.f);  // (0 + 0.5) / 4 · 640
  EXPECT_FLOAT_EQ(p[0].y, 60.f);
  EXPECT_FLOAT_EQ(p[15].x, 560.f);
  EXPECT_FLOAT_EQ(p[15].y, 420.f);
  EXPECT_FLOAT_EQ(p[4].y, 180.f);  // second row
  EXPECT_EQ(build_point_grid(32).size(), 1024u);
  EXPECT_THROW(build_point_grid(0), esam::Error);
}

esam::pipeline::MaskSet segments() {
  esam::pipeline::MaskSet s{40, 30, {}};
  // 0: an L shape (a 20×6 bar and a 6×20 bar), 1: a 10×10 square at the image corner, 2: a 3×3 speck,
  // 3: a 12×10 rectangle.
  cv::Mat l = cv::Mat::zeros(30, 40, CV_8UC1);
  l(cv::Rect(2, 20, 20, 6)) = 255, l(cv::Rect(2, 2, 6, 20)) = 255;
  cv::Mat sq = cv::Mat::zeros(30, 40, CV_8UC1);
  sq(cv::Rect(30, 0, 10, 10)) = 255;
  cv::Mat speck = cv::Mat::zeros(30, 40, CV_8UC1);
  speck(cv::Rect(25, 25, 3, 3)) = 255;
  cv::Mat rect = cv::Mat::zeros(30, 40, CV_8UC1);
  rect(cv::Rect(26, 12, 12, 10)) = 255;
  s.masks = {l, sq, speck, rect};
  return s;
}

TEST(SamPrompts, SegmentPromptsInteriorOrderAndCap) {
  const auto set = segments();
  SegmentPromptOptions o;
  o.min_area = 20;
  const auto p = segment_prompts(set, o);
  ASSERT_EQ(p.size(), 3u);  // the speck (9 px) is too small
  // Largest first: the L (228 px), the rectangle (120), the square (100).
  EXPECT_EQ(p[0].segment, 0);
  EXPECT_EQ(p[0].area, 20 * 6 + 6 * 20 - 12);
  EXPECT_EQ(p[1].segment, 3);
  EXPECT_EQ(p[2].segment, 1);
  for (const auto& q : p) {
    const cv::Mat& m = set.masks[size_t(q.segment)];
    EXPECT_EQ(m.at<uint8_t>(int(q.point.y), int(q.point.x)), 255) << "segment " << q.segment;
  }
  // The square touches the image border: its interior point is its centre, not the border pixel.
  EXPECT_NEAR(p[2].point.x, 34.5, 0.6);
  EXPECT_NEAR(p[2].point.y, 4.5, 0.6);
  // The rectangle's most interior pixel is on its middle rows, as far from all sides as it gets.
  EXPECT_GE(p[1].point.y, 16);
  EXPECT_LE(p[1].point.y, 17);
  EXPECT_GE(p[1].point.x, 30);
  EXPECT_LE(p[1].point.x, 33);
  // The cap keeps the largest.
  o.max_prompts = 2;
  const auto capped = segment_prompts(set, o);
  ASSERT_EQ(capped.size(), 2u);
  EXPECT_EQ(capped[0].segment, 0);
  EXPECT_EQ(capped[1].segment, 3);
  // Equal areas keep the segment order.
  esam::pipeline::MaskSet twins{40, 30, {set.masks[1], set.masks[1].clone()}};
  const auto t = segment_prompts(twins, o);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t[0].segment, 0);
  EXPECT_EQ(t[1].segment, 1);
  EXPECT_EQ(t[0].point, t[1].point);
}

}  // namespace
