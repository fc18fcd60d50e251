// One frame → FrameInput: the sampled points are exactly the back-projected points at the seeded sample
// indices, colours normalised, superpoints contiguous; skipped frames are reported; sequences with mask
// folders and their errors.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/sequence.h"
#include "harness.h"
#include "kernel_expect.h"
#include "pipeline/frame_input.h"
#include "pipeline/mask_files.h"
#include "pipeline/segmenter.h"
#include "test_pipeline_util.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::error_of;

namespace {

constexpr int kW = 40, kH = 30;
const io::Intrinsics kK{45.0, 47.0, 19.5, 14.5};
const io::Pose kPose{0, -1, 0, 0.5, 1, 0, 0, -0.25, 0, 0, 1, 1.5, 0, 0, 0, 1};  // 90° about z + shift

io::RgbdImages random_images(uint64_t seed, int valid_every = 5) {
  test::SplitMix rng(seed);
  io::RgbdImages img;
  img.width = kW, img.height = kH;
  for (int i = 0; i < kW * kH; ++i) {
    img.depth.push_back(rng.below(uint64_t(valid_every)) == 0 ? 0 : uint16_t(500 + rng.below(3000)));
    for (int c = 0; c < 3; ++c) img.rgb.push_back(uint8_t(rng.below(256)));
  }
  return img;
}

pipeline::MaskSet two_masks() {
  pipeline::MaskSet set{kW, kH, {cv::Mat::zeros(kH, kW, CV_8UC1), cv::Mat::zeros(kH, kW, CV_8UC1)}};
  set.masks[0](cv::Rect(0, 0, 25, 20)) = 255;
  set.masks[1](cv::Rect(5, 5, 6, 6)) = 255;
  return set;
}

void check_frame(const pipeline::PreparedFrame& f, const io::RgbdImages& img, const pipeline::FrameOptions& o,
                 size_t index) {
  ASSERT_FALSE(f.skipped) << f.skip_reason;
  const auto cloud = io::backproject(img.depth.data(), img.rgb.data(), kW, kH, kK, kPose, 1e-3);
  EXPECT_EQ(f.valid_pixels, cloud.size());
  const auto pick = io::sample_indices(cloud.size(), o.num_points, pipeline::frame_seed(o.seed, index));
  ASSERT_EQ(f.input.num_points(), o.num_points);
  std::vector<float> xyz, rgb;
  std::vector<double> norm;
  for (size_t i : pick)
    for (int c = 0; c < 3; ++c) {
      xyz.push_back(cloud.xyz[3 * i + size_t(c)]);
      const float v = cloud.rgb[3 * i + size_t(c)];
      rgb.push_back(v);
      norm.push_back((double(v) - model::kColorMean[size_t(c)]) / model::kColorStd[size_t(c)]);
    }
  test::expect_equal(f.input.xyz, xyz, "sampled xyz");
  test::expect_equal(f.rgb255, rgb, "raw colour");
  test::expect_close(f.input.rgb, norm, 1e-6, "normalised colour");
  std::set<int32_t> used(f.input.superpoints.begin(), f.input.superpoints.end());
  EXPECT_EQ(int32_t(used.size()), f.input.num_superpoints);
  EXPECT_EQ(*used.begin(), 0);
  EXPECT_EQ(*used.rbegin(), f.input.num_superpoints - 1);
}

}  // namespace

TEST(PipelineFrameInput, SampledPointsMatchTheDefinition) {
  const io::RgbdImages img = random_images(1);
  pipeline::FrameOptions o;
  o.seed = 9;
  for (size_t n : {300u, 2500u}) {  // fewer than the ~960 valid pixels (no repeats), and more (repeats)
    o.num_points = n;
    const auto f = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, two_masks(), o, 4);
    check_frame(f, img, o, 4);
    EXPECT_EQ(f.num_masks, 2u);
    EXPECT_EQ(f.input.num_superpoints, 2 + 20);  // both masks hit, plus 20 k-means clusters
  }
  o.num_points = 300;
  const auto a = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, two_masks(), o, 4);
  const auto b = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, two_masks(), o, 4);
  const auto c = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, two_masks(), o, 5);
  test::expect_equal(a.input.xyz, b.input.xyz, "deterministic xyz");
  test::expect_equal(a.input.superpoints, b.input.superpoints, "deterministic superpoints");
  EXPECT_NE(a.input.xyz, c.input.xyz);  // each frame has its own sample
  EXPECT_NE(pipeline::frame_seed(9, 4), pipeline::kmeans_seed(9, 4));
  // No masks at all: every point is clustered.
  const auto none = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, {}, o, 4);
  EXPECT_EQ(none.input.num_superpoints, 20);
}

TEST(PipelineFrameInput, SkippedFramesAndErrors) {
  const io::RgbdImages img = random_images(2);
  pipeline::FrameOptions o;
  o.num_points = 100;
  io::Pose nan_pose = kPose;
  nan_pose[7] = std::numeric_limits<double>::quiet_NaN();
  auto f = pipeline::prepare_rgbd_frame(img, kK, nan_pose, 1e-3, io::kNoMaxDepth, two_masks(), o, 0);
  EXPECT_TRUE(f.skipped);
  EXPECT_NE(f.skip_reason.find("non-finite pose"), std::string::npos);
  EXPECT_EQ(f.input.num_points(), 0u);
  // A max depth of 0.6 m leaves about 1/30 of the valid pixels (500–3500 mm): fewer than 100.
  f = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, 0.6, two_masks(), o, 0);
  EXPECT_TRUE(f.skipped);
  EXPECT_NE(f.skip_reason.find("fewer than the minimum 100"), std::string::npos) << f.skip_reason;
  o.min_valid_pixels = 1;
  f = pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, 0.6, two_masks(), o, 0);
  ASSERT_FALSE(f.skipped);
  for (size_t i = 0; i < f.input.num_points(); ++i) EXPECT_LE(f.input.xyz[3 * i + 2], 1.5f + 0.6f + 1e-6f);
  pipeline::MaskSet wrong = two_masks();
  wrong.width = kW + 1;
  EXPECT_NE(error_of([&] {
              pipeline::prepare_rgbd_frame(img, kK, kPose, 1e-3, io::kNoMaxDepth, wrong, o, 0);
            }).find("masks are 41x30 but the frame is 40x30"),
            std::string::npos);
}

TEST(PipelineFrameInput, SequenceWithMaskFolders) {
  const fs::path d = test::fresh_dir("frame_seq");
  for (const char* sub : {"color", "depth", "pose"}) fs::create_directories(d / sub);
  test::write_text_file(d / "intrinsic.txt", "45 0 19.5\n0 47 14.5\n0 0 1\n");
  for (int i = 0; i < 3; ++i) {
    const io::RgbdImages img = random_images(uint64_t(10 + i));
    cv::Mat depth(kH, kW, CV_16UC1), rgb(kH, kW, CV_8UC3);
    std::copy(img.depth.begin(), img.depth.end(), depth.ptr<uint16_t>());
    std::copy(img.rgb.begin(), img.rgb.end(), rgb.ptr<uint8_t>());
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv::imwrite((d / "depth" / (std::to_string(i) + ".png")).string(), depth);
    cv::imwrite((d / "color" / (std::to_string(i) + ".png")).string(), bgr);
    test::write_text_file(
        d / "pose" / (std::to_string(i) + ".txt"),
        i == 1 ? "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n" : "0 -1 0 0.5\n1 0 0 -0.25\n0 0 1 1.5\n0 0 0 1\n");
  }
  const fs::path masks = d / "masks";
  for (int i : {0, 1}) {
    fs::create_directories(masks / std::to_string(i));
    const auto set = two_masks();
    for (size_t k = 0; k < 2; ++k)
      cv::imwrite((masks / std::to_string(i) / (std::to_string(k) + ".png")).string(), set.masks[k]);
  }
  const io::Sequence seq = io::open_sequence(d.string());
  auto source = pipeline::open_mask_source("auto", seq);
  pipeline::FrameOptions o;
  o.num_points = 200;
  o.seed = 3;
  const auto f0 = pipeline::prepare_sequence_frame(seq, 0, *source, o);
  check_frame(f0, io::read_images(seq.frames[0]), o, 0);
  EXPECT_EQ(f0.name, "0");
  EXPECT_EQ(f0.num_masks, 2u);
  const auto f1 = pipeline::prepare_sequence_frame(seq, 1, *source, o);
  EXPECT_TRUE(f1.skipped);
  EXPECT_NE(f1.skip_reason.find("1.txt: non-finite pose"), std::string::npos) << f1.skip_reason;
  // Frame 2 has no mask folder: an error naming it.
  const std::string e = error_of([&] { pipeline::prepare_sequence_frame(seq, 2, *source, o); });
  EXPECT_NE(e.find((masks / "2").string() + ": missing mask folder"), std::string::npos) << e;
  // The segmenter needs no files.
  pipeline::SegmenterSource segmenter;
  EXPECT_FALSE(pipeline::prepare_sequence_frame(seq, 2, segmenter, o).skipped);
  EXPECT_TRUE(f0.gt_instance.empty());  // no gt/frames folder
}

TEST(PipelineFrameInput, PerPixelGroundTruthFollowsEachPoint) {
  // esam synth's gt/frames/{instance,semantic}/NAME.png: each sampled point takes its pixel's ids.
  const fs::path d = test::fresh_dir("frame_gt");
  for (const char* sub : {"color", "depth", "pose", "gt/frames/instance", "gt/frames/semantic"})
    fs::create_directories(d / sub);
  test::write_text_file(d / "intrinsic.txt", "45 0 19.5\n0 47 14.5\n0 0 1\n");
  const io::RgbdImages img = random_images(21);
  cv::Mat depth(kH, kW, CV_16UC1), rgb(kH, kW, CV_8UC3), inst(kH, kW, CV_16UC1), sem(kH, kW, CV_8UC1);
  std::copy(img.depth.begin(), img.depth.end(), depth.ptr<uint16_t>());
  std::copy(img.rgb.begin(), img.rgb.end(), rgb.ptr<uint8_t>());
  for (int p = 0; p < kH * kW; ++p)
    inst.ptr<uint16_t>()[p] = uint16_t(1000 + p), sem.ptr<uint8_t>()[p] = uint8_t(p % 251);
  cv::imwrite((d / "depth" / "0.png").string(), depth);
  cv::imwrite((d / "color" / "0.png").string(), rgb);
  cv::imwrite((d / "gt/frames/instance/0.png").string(), inst);
  cv::imwrite((d / "gt/frames/semantic/0.png").string(), sem);
  test::write_text_file(d / "pose" / "0.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  const io::Sequence seq = io::open_sequence(d.string());
  pipeline::SegmenterSource segmenter;
  pipeline::FrameOptions o;
  o.num_points = 150;
  EXPECT_TRUE(pipeline::prepare_sequence_frame(seq, 0, segmenter, o).gt_instance.empty());  // not asked for
  o.pixel_ground_truth = true;
  const auto f = pipeline::prepare_sequence_frame(seq, 0, segmenter, o);
  ASSERT_FALSE(f.skipped);
  ASSERT_EQ(f.pixels.size(), f.input.num_points());
  ASSERT_EQ(f.gt_instance.size(), f.pixels.size());
  EXPECT_EQ(f.width, kW);
  for (size_t i = 0; i < f.pixels.size(); ++i) {
    EXPECT_EQ(f.gt_instance[i], 1000 + f.pixels[i]);
    EXPECT_EQ(f.gt_semantic[i], f.pixels[i] % 251);
  }
  // A ground-truth image of the wrong size is an error naming it.
  cv::imwrite((d / "gt/frames/instance/0.png").string(), cv::Mat(3, 3, CV_16UC1, cv::Scalar(1)));
  const std::string e = error_of([&] { pipeline::prepare_sequence_frame(seq, 0, segmenter, o); });
  EXPECT_NE(e.find("instance/0.png"), std::string::npos) << e;
}
