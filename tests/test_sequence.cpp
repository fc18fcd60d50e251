// Recording layouts: detection, frame lists, poses and intrinsics, and a clear error naming the file for
// every kind of bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "io/sequence.h"
#include "kernel_expect.h"
#include "pipeline/frame_input.h"
#include "pipeline/mask_files.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::error_of;

namespace {

fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(::testing::TempDir()) / ("esam_seq_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

void write_frame(const fs::path& root, int i, int w = 8, int h = 6, bool empty_depth = false) {
  cv::Mat depth(h, w, CV_16UC1, cv::Scalar(empty_depth ? 0 : 1500));
  cv::Mat color(h, w, CV_8UC3, cv::Scalar(10, 20, 30));
  cv::imwrite((root / "depth" / (std::to_string(i) + ".png")).string(), depth);
  cv::imwrite((root / "color" / (std::to_string(i) + ".png")).string(), color);
  write_text(root / "pose" / (std::to_string(i) + ".txt"),
             "1 0 0 " + std::to_string(i) + "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
}

fs::path esam_layout(const std::string& name, int frames) {
  fs::path d = fresh_dir(name);
  for (const char* sub : {"color", "depth", "pose"}) fs::create_directories(d / sub);
  write_text(d / "intrinsic.txt", "500 0 3.5 0\n0 510 2.5 0\n0 0 1 0\n0 0 0 1\n");
  for (int i = 0; i < frames; ++i) write_frame(d, i);
  return d;
}

// A one-frame esam recording with an 8×6 depth and a colour image `color` of any size (BGR).
fs::path recording_with_colour(const std::string& name, const cv::Mat& color) {
  fs::path d = esam_layout(name, 1);
  cv::imwrite((d / "color" / "0.png").string(), color);
  return d;
}

// Alternating columns of two values: bilinear 2× downscaling averages each pair, nearest picks one.
cv::Mat striped(int w, int h, int type, double even, double odd) {
  cv::Mat m(h, w, type, cv::Scalar::all(even));
  for (int u = 1; u < w; u += 2) m.col(u).setTo(cv::Scalar::all(odd));
  return m;
}

}  // namespace

TEST(IoSequence, EsamLayoutSortedByIntegerName) {
  fs::path d = esam_layout("esam", 12);  // 0..11: integer order puts 10 after 9
  auto s = io::open_sequence(d.string());
  EXPECT_EQ(s.format, "esam");
  ASSERT_EQ(s.frames.size(), 12u);
  EXPECT_EQ(s.frames[10].pose[3], 10.0);
  EXPECT_DOUBLE_EQ(s.K.fx, 500.0);
  EXPECT_DOUBLE_EQ(s.K.fy, 510.0);
  EXPECT_DOUBLE_EQ(s.K.cx, 3.5);
  io::SequenceOptions o;
  o.every = 5;
  o.max_frames = 2;
  auto t = io::open_sequence(d.string(), o);
  ASSERT_EQ(t.frames.size(), 2u);
  EXPECT_EQ(t.frames[1].pose[3], 5.0);
  auto img = io::read_images(s.frames[0]);
  EXPECT_EQ(img.width, 8);
  EXPECT_EQ(img.depth[0], 1500);
  EXPECT_EQ(img.rgb[0], 30);  // RGB order (the PNG stores BGR 10, 20, 30)
}

TEST(IoSequence, BadInputsNameTheFile) {
  EXPECT_NE(error_of([] { io::open_sequence("/nonexistent/rec"); }).find("no such folder"), std::string::npos);
  fs::path empty = fresh_dir("unknown");
  EXPECT_NE(error_of([&] { io::open_sequence(empty.string()); }).find("unknown recording layout"), std::string::npos);
  io::SequenceOptions bad_format;
  bad_format.format = "kitti";
  fs::path d = esam_layout("bad", 2);
  EXPECT_NE(error_of([&] { io::open_sequence(d.string(), bad_format); }).find("unknown format 'kitti'"),
            std::string::npos);

  fs::remove(d / "intrinsic.txt");
  std::string e = error_of([&] { io::open_sequence(d.string()); });
  EXPECT_NE(e.find("intrinsic.txt: missing intrinsics"), std::string::npos) << e;
  io::SequenceOptions with_k;
  with_k.intrinsics = io::Intrinsics{500, 500, 4, 3};
  EXPECT_EQ(io::open_sequence(d.string(), with_k).frames.size(), 2u);

  write_text(d / "intrinsic.txt", "500 0 3.5\n0 x 2.5\n0 0 1\n");
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find("not a number: 'x'"), std::string::npos);
  write_text(d / "intrinsic.txt", "500 0 3.5\n0 500 2.5\n0 0 1\n");

  write_text(d / "pose" / "1.txt", "1 0 0\n");
  e = error_of([&] { io::open_sequence(d.string()); });
  EXPECT_NE(e.find("1.txt: expected a 4×4 matrix"), std::string::npos) << e;
  write_text(d / "pose" / "1.txt", "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  auto s = io::open_sequence(d.string());
  EXPECT_TRUE(io::pose_is_finite(s.frames[0].pose));
  EXPECT_FALSE(io::pose_is_finite(s.frames[1].pose));  // the pipeline skips such frames with a warning
  fs::remove(d / "pose" / "1.txt");
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find("missing pose for frame 1"), std::string::npos);
  write_frame(d, 1);

  // Image problems surface when the frame is read.
  cv::imwrite((d / "color" / "1.png").string(), cv::Mat(5, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  e = error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); });
  EXPECT_NE(e.find("colour is 8x5 but depth"), std::string::npos) << e;
  write_text(d / "color" / "1.png", "not an image");
  EXPECT_NE(
      error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("cannot read the colour image"),
      std::string::npos);
  write_frame(d, 1, 8, 6, true);
  EXPECT_NE(error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("empty depth"),
            std::string::npos);
  cv::imwrite((d / "depth" / "1.png").string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(9)));
  EXPECT_NE(error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("16-bit"),
            std::string::npos);
  fs::remove_all(d / "depth");
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find("depth: missing folder"), std::string::npos);
}

TEST(IoSequence, TumAssociationAndQuaternions) {
  fs::path d = fresh_dir("tum");
  fs::create_directories(d / "rgb");
  fs::create_directories(d / "depth");
  cv::imwrite((d / "rgb" / "a.png").string(), cv::Mat(6, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  cv::imwrite((d / "depth" / "a.png").string(), cv::Mat(6, 8, CV_16UC1, cv::Scalar(5000)));
  write_text(d / "rgb.txt", "# color images\n1.000 rgb/a.png\n2.000 rgb/a.png\n");
  write_text(d / "depth.txt", "# depth maps\n1.010 depth/a.png\n1.500 depth/a.png\n2.005 depth/a.png\n");
  // A rotation of 90° about z (qz = qw = √½) and a translation.
  write_text(d / "groundtruth.txt",
             "# tx ty tz qx qy qz qw\n1.005 1 2 3 0 0 0.70710678 0.70710678\n2.0 0 0 0 0 0 0 1\n");
  auto s = io::open_sequence(d.string());
  EXPECT_EQ(s.format, "tum");
  ASSERT_EQ(s.frames.size(), 2u);  // the depth frame at 1.5 s has no colour within 20 ms
  EXPECT_DOUBLE_EQ(s.depth_scale, 1.0 / 5000.0);
  const auto& p = s.frames[0].pose;
  EXPECT_NEAR(p[0], 0.0, 1e-7);
  EXPECT_NEAR(p[1], -1.0, 1e-7);
  EXPECT_NEAR(p[4], 1.0, 1e-7);
  EXPECT_DOUBLE_EQ(p[3], 1.0);
  EXPECT_DOUBLE_EQ(p[11], 3.0);
  EXPECT_FALSE(s.warnings.empty());  // default intrinsics are announced
}

TEST(IoSequence, SharedRedwoodRecordings) {
  fs::path root;
  for (const char* base : {"../shared/data", "../../shared/data", "../../../shared/data"})
    if (fs::exists(fs::path(base) / "open3d-rgbd5")) root = base;
  if (root.empty()) GTEST_SKIP() << "../shared/data is not present in this checkout";
  auto five = io::open_sequence((root / "open3d-rgbd5").string());
  EXPECT_EQ(five.format, "redwood");
  EXPECT_EQ(five.frames.size(), 5u);
  EXPECT_NE(five.intrinsics_source.find("camera_primesense.json"), std::string::npos);
  EXPECT_DOUBLE_EQ(five.K.cx, 319.5);
  auto living = io::open_sequence((root / "livingroom1-micro").string());
  EXPECT_EQ(living.frames.size(), 211u);
  EXPECT_EQ(living.intrinsics_source, "PrimeSense defaults");
  auto img = io::read_images(living.frames[0]);
  EXPECT_EQ(img.width, 640);
  EXPECT_EQ(img.height, 480);
}

TEST(IoSequence, ColourOfAnotherSizeIsResizedToTheDepth) {
  // ScanNet's raw export: colour larger than the depth, same view. Colour 16×12 against depth 8×6.
  const fs::path d = recording_with_colour("resize", cv::Mat(12, 16, CV_8UC3, cv::Scalar(10, 20, 30)));
  const io::Sequence seq = io::open_sequence(d.string());
  const io::RgbdImages img = io::read_images(seq.frames[0]);
  EXPECT_EQ(img.width, 8);
  EXPECT_EQ(img.height, 6);
  EXPECT_EQ(img.color_width, 16);
  EXPECT_EQ(img.color_height, 12);
  EXPECT_TRUE(img.color_resized);
  ASSERT_EQ(img.rgb.size(), 8u * 6u * 3u);
  EXPECT_EQ(img.rgb[3 * 20 + 0], 30);  // RGB order of the BGR 10, 20, 30 constant
  EXPECT_EQ(img.rgb[3 * 20 + 1], 20);
  EXPECT_EQ(img.rgb[3 * 20 + 2], 10);
  EXPECT_EQ(img.notice, "colour 16x12 resized to the depth's 8x6");

  // Bilinear, as cv2.resize's default: stripes of 0 and 200 average to 100.
  cv::imwrite((d / "color" / "0.png").string(), striped(16, 12, CV_8UC3, 0, 200));
  const io::RgbdImages stripes = io::read_images(seq.frames[0]);
  EXPECT_EQ(stripes.rgb[3 * 9], 100);

  // Same size: nothing to say.
  write_frame(d, 0);
  const io::RgbdImages same = io::read_images(seq.frames[0]);
  EXPECT_FALSE(same.color_resized);
  EXPECT_EQ(same.color_width, 8);
  EXPECT_EQ(same.notice, "");
}

TEST(IoSequence, ColourOfAnotherAspectIsRefused) {
  const fs::path d = recording_with_colour("aspect", cv::Mat(9, 16, CV_8UC3, cv::Scalar(1, 2, 3)));  // 16:9 vs 4:3
  const io::Sequence seq = io::open_sequence(d.string());
  const std::string e = error_of([&] { io::read_images(seq.frames[0]); });
  EXPECT_NE(e.find((d / "color" / "0.png").string()), std::string::npos) << e;
  EXPECT_NE(e.find((d / "depth" / "0.png").string()), std::string::npos) << e;
  EXPECT_NE(e.find("colour is 16x9"), std::string::npos) << e;
  EXPECT_NE(e.find("is 8x6"), std::string::npos) << e;
  EXPECT_NE(e.find("aspect ratios differ by more than 5 %"), std::string::npos) << e;
}

TEST(IoSequence, MaskAtTheColourSizeIsResizedToTheDepth) {
  const fs::path d = recording_with_colour("resize_masks", cv::Mat(12, 16, CV_8UC3, cv::Scalar(10, 20, 30)));
  const io::Sequence seq = io::open_sequence(d.string());
  const io::RgbdImages img = io::read_images(seq.frames[0]);

  // Label PNG at the colour's 16×12: nearest neighbour keeps label values (stripes of 3 and 5 stay 3,
  // no averaged 4), so one mask covers the whole 8×6 frame.
  const fs::path labels = d / "labels";
  fs::create_directories(labels);
  cv::imwrite((labels / "0.png").string(), striped(16, 12, CV_16UC1, 3, 5));
  pipeline::MaskFileSource label_source(labels.string());
  const pipeline::MaskSet set = label_source.masks_for(seq, 0, img);
  EXPECT_EQ(set.width, 8);
  EXPECT_EQ(set.height, 6);
  ASSERT_EQ(set.masks.size(), 1u);
  EXPECT_EQ(set.masks[0].cols, 8);
  EXPECT_EQ(cv::countNonZero(set.masks[0]), 48);

  // A binary mask at the colour's size (left half) and one at the depth's size are both accepted.
  const fs::path binary = d / "masks";
  fs::create_directories(binary / "0");
  cv::Mat left = cv::Mat::zeros(12, 16, CV_8UC1);
  left(cv::Rect(0, 0, 8, 12)) = 255;
  cv::imwrite((binary / "0" / "0.png").string(), left);
  cv::imwrite((binary / "0" / "1.png").string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(255)));
  pipeline::MaskFileSource binary_source(binary.string());
  const pipeline::MaskSet both = binary_source.masks_for(seq, 0, img);
  ASSERT_EQ(both.masks.size(), 2u);
  EXPECT_EQ(cv::countNonZero(both.masks[0]), 24);
  EXPECT_EQ(cv::countNonZero(both.masks[1]), 48);

  // The prepared frame carries the images' notice, for the tool to print once.
  pipeline::FrameOptions o;
  o.num_points = 16;
  o.min_valid_pixels = 1;
  const pipeline::PreparedFrame f = pipeline::prepare_sequence_frame(seq, 0, binary_source, o);
  EXPECT_FALSE(f.skipped) << f.skip_reason;
  EXPECT_EQ(f.notice, "colour 16x12 resized to the depth's 8x6");

  // Any other size is still an error naming the file.
  cv::imwrite((binary / "0" / "1.png").string(), cv::Mat(10, 10, CV_8UC1, cv::Scalar(255)));
  const std::string e = error_of([&] { binary_source.masks_for(seq, 0, img); });
  EXPECT_NE(e.find((binary / "0" / "1.png").string()), std::string::npos) << e;
  EXPECT_NE(e.find("mask is 10x10 but the frame is 8x6 (its colour 16x12 before resizing)"), std::string::npos) << e;
  // Without a resized colour, the colour's size is no excuse.
  const std::string direct =
      error_of([&] { pipeline::read_frame_masks(labels.string(), pipeline::MaskFileLayout::label, "0", 8, 6); });
  EXPECT_NE(direct.find("mask is 16x12 but the frame is 8x6"), std::string::npos) << direct;
}
