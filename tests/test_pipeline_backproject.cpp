// Back-projection keeping each point's pixel, the --max-depth cut, and seeded sampling, against a
// per-pixel reference written from the definition (docs/inference.md §2.1).
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/rgbd.h"
#include "io/sequence.h"
#include "harness.h"
#include "kernel_expect.h"
#include "test_pipeline_util.h"

using namespace esam;
using esam::test::error_of;

namespace {

struct Frame {
  int w = 37, h = 23;
  std::vector<uint16_t> depth;
  std::vector<uint8_t> rgb;
  io::Intrinsics K{61.5, 58.25, 18.3, 11.7};
  io::Pose pose{};
};

// A random frame: depths 0 (a quarter of the pixels) or 300–6000 units, a random rotation (unit
// quaternion) and translation.
Frame random_frame(uint64_t seed) {
  test::SplitMix rng(seed);
  Frame f;
  for (int i = 0; i < f.w * f.h; ++i) {
    f.depth.push_back(rng.below(4) == 0 ? 0 : uint16_t(300 + rng.below(5700)));
    for (int c = 0; c < 3; ++c) f.rgb.push_back(uint8_t(rng.below(256)));
  }
  double q[4], n = 0;
  for (double& v : q) v = rng.uniform(-1, 1), n += v * v;
  n = std::sqrt(n);
  const double x = q[0] / n, y = q[1] / n, z = q[2] / n, w = q[3] / n;
  f.pose = {1 - 2 * (y * y + z * z),
            2 * (x * y - z * w),
            2 * (x * z + y * w),
            rng.uniform(-3, 3),
            2 * (x * y + z * w),
            1 - 2 * (x * x + z * z),
            2 * (y * z - x * w),
            rng.uniform(-3, 3),
            2 * (x * z - y * w),
            2 * (y * z + x * w),
            1 - 2 * (x * x + y * y),
            rng.uniform(-3, 3),
            0,
            0,
            0,
            1};
  return f;
}

// The world point of pixel (u, v) straight from the definition, in double.
std::array<double, 3> reference_point(const Frame& f, int u, int v, double scale) {
  const double z = f.depth[size_t(v * f.w + u)] * scale;
  const double cam[4] = {(u - f.K.cx) * z / f.K.fx, (v - f.K.cy) * z / f.K.fy, z, 1.0};
  std::array<double, 3> p{};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) p[size_t(r)] += f.pose[size_t(4 * r + c)] * cam[c];
  return p;
}

void expect_matches_reference(const Frame& f, double scale, double max_depth) {
  const io::PointCloud pc = io::backproject(f.depth.data(), f.rgb.data(), f.w, f.h, f.K, f.pose, scale, max_depth);
  ASSERT_EQ(pc.pixel.size(), pc.size());
  std::vector<int32_t> want_pixels;
  std::vector<double> want_xyz;
  std::vector<float> want_rgb;
  for (int v = 0; v < f.h; ++v)
    for (int u = 0; u < f.w; ++u) {
      const size_t p = size_t(v * f.w + u);
      if (f.depth[p] == 0 || f.depth[p] * scale > max_depth) continue;
      want_pixels.push_back(int32_t(p));
      for (double c : reference_point(f, u, v, scale)) want_xyz.push_back(c);
      for (int c = 0; c < 3; ++c) want_rgb.push_back(float(f.rgb[3 * p + size_t(c)]));
    }
  test::expect_equal(pc.pixel, want_pixels, "pixel indices");
  test::expect_close(pc.xyz, want_xyz, 1e-6, "world points");
  test::expect_equal(pc.rgb, want_rgb, "colours");
}

}  // namespace

TEST(PipelineBackproject, PointsKeepTheirPixelAndMatchTheDefinition) {
  for (uint64_t seed : {1u, 2u, 3u}) expect_matches_reference(random_frame(seed), 1e-3, io::kNoMaxDepth);
}

TEST(PipelineBackproject, MaxDepthDropsDeeperPixels) {
  const Frame f = random_frame(7);
  expect_matches_reference(f, 1e-3, 2.5);
  const auto all = io::backproject(f.depth.data(), f.rgb.data(), f.w, f.h, f.K, f.pose, 1e-3);
  const auto cut = io::backproject(f.depth.data(), f.rgb.data(), f.w, f.h, f.K, f.pose, 1e-3, 2.5);
  EXPECT_LT(cut.size(), all.size());  // the random depths reach 6 m
  EXPECT_GT(cut.size(), 0u);
}

TEST(PipelineBackproject, SamplingIsSeededAndCarriesPixels) {
  const Frame f = random_frame(11);
  const auto pc = io::backproject(f.depth.data(), f.rgb.data(), f.w, f.h, f.K, f.pose, 1e-3);
  const size_t m = pc.size();
  const auto a = io::sample_indices(m, 300, 5), b = io::sample_indices(m, 300, 5), c = io::sample_indices(m, 300, 6);
  test::expect_equal(a, b, "same seed");
  EXPECT_NE(a, c);
  EXPECT_EQ(std::set<size_t>(a.begin(), a.end()).size(), a.size());  // without replacement when m ≥ n
  const auto over = io::sample_indices(m, 3 * m, 5);                 // with replacement otherwise
  EXPECT_EQ(over.size(), 3 * m);
  for (size_t i : over) EXPECT_LT(i, m);
  const io::PointCloud s = io::sample_points(pc, 300, 5);
  ASSERT_EQ(s.size(), 300u);
  for (size_t i = 0; i < 300; ++i) {
    EXPECT_EQ(s.pixel[i], pc.pixel[a[i]]);
    EXPECT_EQ(s.xyz[3 * i + 2], pc.xyz[3 * a[i] + 2]);
  }
  EXPECT_NE(error_of([] { io::sample_indices(0, 5, 1); }).find("no valid depth pixels"), std::string::npos);
}

TEST(PipelineBackproject, SequenceMaxDepthOption) {
  const auto d = test::fresh_dir("maxdepth");
  for (const char* sub : {"color", "depth", "pose"}) std::filesystem::create_directories(d / sub);
  test::write_text_file(d / "intrinsic.txt", "50 0 4\n0 50 3\n0 0 1\n");
  test::write_text_file(d / "pose" / "0.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  cv::Mat depth(6, 8, CV_16UC1, cv::Scalar(1500));
  depth(cv::Rect(0, 0, 8, 2)) = 3000;  // two rows at 3 m
  cv::imwrite((d / "depth" / "0.png").string(), depth);
  cv::imwrite((d / "color" / "0.png").string(), cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_EQ(io::load_frame_points(io::open_sequence(d.string()), 0).size(), 48u);
  io::SequenceOptions o;
  o.max_depth = 2.0;
  const auto seq = io::open_sequence(d.string(), o);
  EXPECT_EQ(seq.max_depth, 2.0);
  const auto pc = io::load_frame_points(seq, 0);
  ASSERT_EQ(pc.size(), 32u);
  EXPECT_EQ(pc.pixel.front(), 16);  // the first pixel of row 2
  o.max_depth = -1;
  EXPECT_NE(error_of([&] { io::open_sequence(d.string(), o); }).find("--max-depth: must be positive"),
            std::string::npos);
}
