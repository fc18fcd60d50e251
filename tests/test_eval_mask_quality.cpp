// 2D mask quality against per-frame instance ground truth (host/eval/mask_quality.h): the four mask
// classes and the found fraction on hand-made images, and `esam eval --masks` on a small synthetic scene.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "cli_util.h"
#include "eval/mask_quality.h"

namespace fs = std::filesystem;

namespace {

using esam::eval::MaskClass;

// 30×20 ground truth: object 1 (10×10), object 2 (10×12), object 3 (2×2, too small to count), the rest 0.
cv::Mat ground_truth() {
  cv::Mat gt = cv::Mat::zeros(20, 30, CV_16UC1);
  gt(cv::Rect(1, 1, 10, 10)) = 1;
  gt(cv::Rect(15, 2, 10, 12)) = 2;
  gt(cv::Rect(26, 15, 2, 2)) = 3;
  return gt;
}

cv::Mat rect_mask(cv::Rect r) {
  cv::Mat m = cv::Mat::zeros(20, 30, CV_8UC1);
  m(r) = 255;
  return m;
}

TEST(EvalMaskQuality, ClassesAndFoundFraction) {
  esam::pipeline::MaskSet set{30, 20, {}};
  set.masks.push_back(rect_mask({1, 1, 10, 9}));   // whole: IoU 0.9 with object 1
  set.masks.push_back(rect_mask({15, 2, 8, 3}));   // part: inside object 2, IoU 24/120
  set.masks.push_back(rect_mask({0, 12, 20, 8}));  // stuff: 150 of 160 pixels on instance 0
  set.masks.push_back(rect_mask({6, 1, 10, 10}));  // mixed: half on object 1, a column on object 2, the rest 0
  set.masks.push_back(rect_mask({15, 10, 4, 5}));  // part: exactly 16 of its 20 pixels (0.8) inside object 2
  const auto f = esam::eval::frame_mask_quality(set, ground_truth());
  ASSERT_EQ(f.mask_classes.size(), 5u);
  EXPECT_EQ(f.mask_classes[0], MaskClass::whole);
  EXPECT_EQ(f.mask_classes[1], MaskClass::part);
  EXPECT_EQ(f.mask_classes[2], MaskClass::stuff);
  EXPECT_EQ(f.mask_classes[3], MaskClass::mixed);
  EXPECT_EQ(f.mask_classes[4], MaskClass::part);
  EXPECT_EQ(f.visible_objects, 2);  // object 3 has 4 pixels, under the default 100
  EXPECT_EQ(f.found, 1);
  EXPECT_NEAR(f.found_iou_sum, 0.9, 1e-12);
  // With a lower visibility bar object 3 counts (and is not found).
  esam::eval::MaskQualityOptions o;
  o.min_visible_pixels = 4;
  EXPECT_EQ(esam::eval::frame_mask_quality(set, ground_truth(), o).visible_objects, 3);
  o.min_visible_pixels = 101;  // object 1 (100 px) drops out too
  EXPECT_EQ(esam::eval::frame_mask_quality(set, ground_truth(), o).visible_objects, 1);
  // A mask exactly on object 2 finds it; the aggregate adds the frames.
  set.masks.push_back(rect_mask({15, 2, 10, 12}));
  const auto g = esam::eval::frame_mask_quality(set, ground_truth());
  EXPECT_EQ(g.found, 2);
  const auto q = esam::eval::aggregate_mask_quality({f, g}, {});
  EXPECT_EQ(q.masks, 11);
  EXPECT_DOUBLE_EQ(q.masks_per_frame(), 5.5);
  EXPECT_DOUBLE_EQ(q.found_fraction(), 3.0 / 4.0);
  EXPECT_DOUBLE_EQ(q.class_fraction(MaskClass::whole), 3.0 / 11.0);
  EXPECT_DOUBLE_EQ(q.class_fraction(MaskClass::mixed), 2.0 / 11.0);
  EXPECT_DOUBLE_EQ(q.class_fraction(MaskClass::part), 4.0 / 11.0);
  EXPECT_NEAR(q.mean_found_iou(), (0.9 + 0.9 + 1.0) / 3, 1e-12);
  // A mask of another size is an error.
  set.masks.push_back(cv::Mat::zeros(10, 10, CV_8UC1));
  EXPECT_THROW(esam::eval::frame_mask_quality(set, ground_truth()), esam::Error);
}

using esam::test::esam_binary;
using Result = esam::test::CliResult;
using esam::test::run_esam;

TEST(EvalMaskQuality, CliOnASyntheticScene) {
  const fs::path dir = fs::temp_directory_path() / ("esam_eval_masks_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string scene = (dir / "scene").string();
  auto r = run_esam("synth --out " + scene + " --seed 5 --preset small --frames 2");
  ASSERT_EQ(r.code, 0) << r.output;

  // Oracle masks are the visible instances themselves: every visible object found.
  const std::string json = (dir / "oracle.json").string();
  r = run_esam("eval --masks " + scene + "/masks/oracle --gt " + scene + " --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("objects found"), std::string::npos) << r.output;
  nlohmann::json j;
  std::ifstream(json) >> j;
  EXPECT_EQ(j["frames"], 2);
  EXPECT_GT(j["visible_objects"].get<int>(), 0);
  EXPECT_DOUBLE_EQ(j["found_fraction"].get<double>(), 1.0);
  EXPECT_EQ(j["classes"]["part"]["count"], 0);
  EXPECT_EQ(j["classes"]["mixed"]["count"], 0);
  EXPECT_GT(j["classes"]["stuff"]["count"].get<int>(), 0);

  // sam-like masks score below the oracle and include parts; the gt/ folder works as --gt too.
  r = run_esam("eval --masks " + scene + "/masks/sam-like --gt " + scene + "/gt --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream(json) >> j;
  EXPECT_LE(j["found_fraction"].get<double>(), 1.0);
  EXPECT_GT(j["masks"].get<int>(), 0);

  // The built-in segmenter on the scene's images.
  r = run_esam("eval --masks segmenter --gt " + scene);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("mask quality: segmenter"), std::string::npos) << r.output;

  // Clear errors: a missing folder, a frame without masks, a scene without instance images.
  r = run_esam("eval --masks " + scene + "/masks/none --gt " + scene);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("masks/none: no such mask folder"), std::string::npos) << r.output;
  fs::remove_all(scene + "/masks/fastsam-like/1");
  r = run_esam("eval --masks " + scene + "/masks/fastsam-like --gt " + scene);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("fastsam-like/1: missing mask folder for this frame"), std::string::npos) << r.output;
  r = run_esam("eval --masks " + scene + "/masks/oracle --gt " + scene + "/color");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("no ground-truth instance images"), std::string::npos) << r.output;
  // --masks and --pred exclude each other; one of them is needed.
  r = run_esam("eval --masks " + scene + "/masks/oracle --pred " + scene + " --gt " + scene);
  EXPECT_NE(r.code, 0);
  r = run_esam("eval --gt " + scene);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("give --pred RUN"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

}  // namespace
