// 2D mask files: label PNGs and per-frame folders of binary PNGs, layout detection, the factory, and a
// clear error naming the file for a missing, unreadable or wrong-sized mask.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/sequence.h"
#include "kernel_expect.h"
#include "pipeline/mask_files.h"
#include "test_pipeline_util.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::error_of;

namespace {

constexpr int kW = 29, kH = 19;

std::vector<uint8_t> bytes_of(const cv::Mat& m) {
  cv::Mat c = m.isContinuous() ? m : m.clone();
  return {c.ptr<uint8_t>(), c.ptr<uint8_t>() + c.total() * c.elemSize()};
}

// Random binary masks (rectangles of random size, so they overlap and nest).
std::vector<cv::Mat> random_masks(int count, uint64_t seed) {
  test::SplitMix rng(seed);
  std::vector<cv::Mat> masks;
  for (int k = 0; k < count; ++k) {
    cv::Mat m = cv::Mat::zeros(kH, kW, CV_8UC1);
    const int x = int(rng.below(kW - 2)), y = int(rng.below(kH - 2));
    const int w = 1 + int(rng.below(uint64_t(kW - x))), h = 1 + int(rng.below(uint64_t(kH - y)));
    m(cv::Rect(x, y, w, h)) = 255;
    masks.push_back(m);
  }
  return masks;
}

void write_binary_frame(const fs::path& dir, const std::string& stem, const std::vector<cv::Mat>& masks) {
  fs::create_directories(dir / stem);
  for (size_t k = 0; k < masks.size(); ++k) cv::imwrite((dir / stem / (std::to_string(k) + ".png")).string(), masks[k]);
}

// A one-frame esam recording of kW × kH, with frame name "0".
fs::path recording(const std::string& name) {
  fs::path d = test::fresh_dir(name);
  for (const char* sub : {"color", "depth", "pose"}) fs::create_directories(d / sub);
  test::write_text_file(d / "intrinsic.txt", "40 0 14\n0 40 9\n0 0 1\n");
  test::write_text_file(d / "pose" / "0.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  cv::imwrite((d / "depth" / "0.png").string(), cv::Mat(kH, kW, CV_16UC1, cv::Scalar(1200)));
  cv::imwrite((d / "color" / "0.png").string(), cv::Mat(kH, kW, CV_8UC3, cv::Scalar(40, 90, 140)));
  return d;
}

}  // namespace

TEST(PipelineMaskFiles, LabelPngOneMaskPerLabelInLabelOrder) {
  const fs::path d = test::fresh_dir("labels16");
  test::SplitMix rng(3);
  const uint16_t values[] = {0, 0, 9, 300, 5, 65535};
  cv::Mat labels(kH, kW, CV_16UC1);
  for (int v = 0; v < kH; ++v)
    for (int u = 0; u < kW; ++u) labels.at<uint16_t>(v, u) = values[rng.below(6)];
  cv::imwrite((d / "17.png").string(), labels);
  const pipeline::MaskSet set =
      pipeline::read_frame_masks(d.string(), pipeline::detect_mask_layout(d.string()), "17", kW, kH);
  EXPECT_EQ(pipeline::detect_mask_layout(d.string()), pipeline::MaskFileLayout::label);
  ASSERT_EQ(set.masks.size(), 4u);
  const uint16_t order[] = {5, 9, 300, 65535};
  for (size_t k = 0; k < 4; ++k) {
    cv::Mat want = labels == order[k];  // 0 / 255
    test::expect_equal(bytes_of(set.masks[k]), bytes_of(want), "label " + std::to_string(order[k]));
  }
  // 8-bit label images work the same way.
  cv::Mat small;
  labels.convertTo(small, CV_8UC1, 1.0 / 300.0);  // 0, 0 (9), 1 (300), 0 (5), 218 (65535)
  cv::imwrite((d / "18.png").string(), small);
  EXPECT_EQ(pipeline::read_frame_masks(d.string(), pipeline::MaskFileLayout::label, "18", kW, kH).masks.size(), 2u);
}

TEST(PipelineMaskFiles, BinaryFolderInIntegerOrder) {
  const fs::path d = test::fresh_dir("binary");
  const auto masks = random_masks(12, 5);  // 0..11: 10 and 11 come after 9
  write_binary_frame(d, "4", masks);
  fs::create_directories(d / "5");  // an empty folder: no masks
  EXPECT_EQ(pipeline::detect_mask_layout(d.string()), pipeline::MaskFileLayout::binary);
  const auto set = pipeline::read_frame_masks(d.string(), pipeline::MaskFileLayout::binary, "4", kW, kH);
  EXPECT_EQ(set.width, kW);
  EXPECT_EQ(set.height, kH);
  ASSERT_EQ(set.masks.size(), masks.size());
  for (size_t k = 0; k < masks.size(); ++k)
    test::expect_equal(bytes_of(set.masks[k]), bytes_of(masks[k]), "mask " + std::to_string(k));
  EXPECT_TRUE(pipeline::read_frame_masks(d.string(), pipeline::MaskFileLayout::binary, "5", kW, kH).masks.empty());
  // Non-zero means inside: a mask stored as 0/1 reads as 0/255.
  cv::imwrite((d / "4" / "0.png").string(), masks[0] / 255);
  test::expect_equal(
      bytes_of(pipeline::read_frame_masks(d.string(), pipeline::MaskFileLayout::binary, "4", kW, kH).masks[0]),
      bytes_of(masks[0]), "0/1 mask");
}

TEST(PipelineMaskFiles, ErrorsNameTheFile) {
  using pipeline::MaskFileLayout;
  const fs::path d = test::fresh_dir("mask_errors");
  write_binary_frame(d, "0", random_masks(3, 9));
  auto read = [&](const std::string& stem, MaskFileLayout layout = MaskFileLayout::binary) {
    return error_of([&] { pipeline::read_frame_masks(d.string(), layout, stem, kW, kH); });
  };
  std::string e = read("1");
  EXPECT_NE(e.find((d / "1").string() + ": missing mask folder"), std::string::npos) << e;
  cv::imwrite((d / "0" / "1.png").string(), cv::Mat::zeros(kH + 1, kW, CV_8UC1));
  e = read("0");
  EXPECT_NE(e.find((d / "0" / "1.png").string()), std::string::npos) << e;
  EXPECT_NE(e.find("mask is 29x20 but the frame is 29x19"), std::string::npos) << e;
  cv::imwrite((d / "0" / "1.png").string(), cv::Mat::zeros(kH, kW, CV_16UC1));
  EXPECT_NE(read("0").find("single-channel 8-bit"), std::string::npos);
  test::write_text_file(d / "0" / "1.png", "not a png");
  EXPECT_NE(read("0").find("cannot read the mask image"), std::string::npos);
  fs::remove(d / "0" / "1.png");
  cv::imwrite((d / "0" / "a.png").string(), cv::Mat::zeros(kH, kW, CV_8UC1));
  EXPECT_NE(read("0").find("must be named <k>.png"), std::string::npos);
  fs::remove(d / "0" / "a.png");
  EXPECT_EQ(read("0"), "");

  e = read("7", MaskFileLayout::label);
  EXPECT_NE(e.find((d / "7.png").string() + ": missing mask file"), std::string::npos) << e;
  cv::imwrite((d / "7.png").string(), cv::Mat::zeros(kH, kW, CV_8UC3));
  EXPECT_NE(read("7", MaskFileLayout::label).find("single-channel 16-bit or 8-bit"), std::string::npos);

  // Layout detection.
  EXPECT_NE(error_of([&] { pipeline::detect_mask_layout(d.string()); }).find("holds both"), std::string::npos);
  EXPECT_NE(error_of([&] { pipeline::detect_mask_layout((d / "nope").string()); }).find("no such mask folder"),
            std::string::npos);
  const fs::path empty = test::fresh_dir("mask_empty");
  EXPECT_NE(error_of([&] { pipeline::detect_mask_layout(empty.string()); }).find("empty mask folder"),
            std::string::npos);
}

TEST(PipelineMaskFiles, SourceFollowsFrameNamesAndFactory) {
  const fs::path rec = recording("mask_rec");
  const io::Sequence seq = io::open_sequence(rec.string());
  const io::RgbdImages img = io::read_images(seq.frames[0]);
  ASSERT_EQ(seq.frames[0].name, "0");

  // No masks/ folder: auto falls back to the segmenter.
  EXPECT_EQ(pipeline::open_mask_source("auto", seq)->name(), "segmenter");
  EXPECT_EQ(pipeline::open_mask_source("segmenter", seq)->name(), "segmenter");
  EXPECT_NE(error_of([&] {
              pipeline::open_mask_source((rec / "nowhere").string(), seq);
            }).find("not 'auto', 'segmenter' or a mask folder"),
            std::string::npos);

  const auto masks = random_masks(4, 21);
  write_binary_frame(rec / "masks", "0", masks);
  auto source = pipeline::open_mask_source("auto", seq);
  EXPECT_NE(source->name().find("binary mask folders"), std::string::npos) << source->name();
  const auto set = source->masks_for(seq, 0, img);
  ASSERT_EQ(set.masks.size(), 4u);
  test::expect_equal(bytes_of(set.masks[3]), bytes_of(masks[3]), "mask 3");

  // An explicit folder of label PNGs.
  const fs::path labels = rec / "labels";
  fs::create_directories(labels);
  cv::Mat lab = cv::Mat::zeros(kH, kW, CV_16UC1);
  lab(cv::Rect(2, 2, 5, 5)) = 7;
  cv::imwrite((labels / "0.png").string(), lab);
  auto from_labels = pipeline::open_mask_source(labels.string(), seq);
  EXPECT_NE(from_labels->name().find("label PNGs"), std::string::npos);
  EXPECT_EQ(cv::countNonZero(from_labels->masks_for(seq, 0, img).masks.at(0)), 25);
  // A frame image of another size than the masks is an error naming the mask file.
  io::RgbdImages bigger = img;
  bigger.width += 1;
  EXPECT_NE(error_of([&] { from_labels->masks_for(seq, 0, bigger); }).find((labels / "0.png").string()),
            std::string::npos);
}
