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
  write_text(root / "pose" / (std::to_string(i) + ".txt"), "1 0 0 " + std::to_string(i) + "\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
}

fs::path esam_layout(const std::string& name, int frames) {
  fs::path d = fresh_dir(name);
  for (const char* sub : {"color", "depth", "pose"}) fs::create_directories(d / sub);
  write_text(d / "intrinsic.txt", "500 0 3.5 0\n0 510 2.5 0\n0 0 1 0\n0 0 0 1\n");
  for (int i = 0; i < frames; ++i) write_frame(d, i);
  return d;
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
  EXPECT_NE(error_of([&] { io::open_sequence(d.string(), bad_format); }).find("unknown format 'kitti'"), std::string::npos);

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
  EXPECT_NE(error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("cannot read the colour image"),
            std::string::npos);
  write_frame(d, 1, 8, 6, true);
  EXPECT_NE(error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("empty depth"),
            std::string::npos);
  cv::imwrite((d / "depth" / "1.png").string(), cv::Mat(6, 8, CV_8UC1, cv::Scalar(9)));
  EXPECT_NE(error_of([&] { io::read_images(io::open_sequence(d.string()).frames[1]); }).find("16-bit"), std::string::npos);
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
  write_text(d / "groundtruth.txt", "# tx ty tz qx qy qz qw\n1.005 1 2 3 0 0 0.70710678 0.70710678\n2.0 0 0 0 0 0 0 1\n");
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
