// Inputs far beyond what a recording holds get clear errors or bounded work, never an out-of-memory kill:
// images over the decoder's pixel limit (refused from the header, before any pixel is decoded, whatever the
// file claims) and recordings that list 100,000 frames (associated in linear-logarithmic time, streamed).
#include <chrono>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cli_util.h"
#include "esam/error.h"
#include "io/image_limits.h"
#include "io/sequence.h"
#include "kernel_expect.h"
#include "tiny_recording.h"

namespace fs = std::filesystem;
using esam::test::error_of;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("esam_limits_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

std::string be32(uint32_t v) { return {char(v >> 24), char(v >> 16), char(v >> 8), char(v)}; }
std::string be16(uint32_t v) { return {char(v >> 8), char(v)}; }

// The start of a PNG claiming w×h: the signature and the IHDR chunk (the pixels never come).
std::string png_header(uint32_t w, uint32_t h) {
  return std::string("\x89PNG\r\n\x1a\n", 8) + be32(13) + "IHDR" + be32(w) + be32(h) +
         std::string("\x10\x00\x00\x00\x00", 5);
}

// The start of a JPEG claiming w×h: SOI, an APP0 segment, then a baseline start-of-frame.
std::string jpeg_header(uint32_t w, uint32_t h) {
  return std::string("\xFF\xD8\xFF\xE0", 4) + be16(16) + std::string("JFIF\0\x01\x01\0\0\x01\0\x01\0\0", 14) +
         std::string("\xFF\xC0", 2) + be16(11) + std::string("\x08", 1) + be16(h) + be16(w) +
         std::string("\x01\x01\x11\x00", 4);
}

}  // namespace

TEST(IoLimits, HeaderSizesOfRealImages) {
  const fs::path d = temp_dir("header");
  ASSERT_TRUE(cv::imwrite((d / "a.png").string(), cv::Mat(37, 53, CV_16UC1, cv::Scalar(7))));
  ASSERT_TRUE(cv::imwrite((d / "b.jpg").string(), cv::Mat(41, 29, CV_8UC3, cv::Scalar(1, 2, 3))));
  EXPECT_EQ(esam::io::image_header_size((d / "a.png").string()), std::make_pair(53, 37));
  EXPECT_EQ(esam::io::image_header_size((d / "b.jpg").string()), std::make_pair(29, 41));
  write_bytes(d / "c.bmp", "BM not parsed");
  EXPECT_FALSE(esam::io::image_header_size((d / "c.bmp").string()).has_value());
  EXPECT_FALSE(esam::io::image_header_size((d / "missing.png").string()).has_value());
  write_bytes(d / "short.png", "\x89PN");
  EXPECT_FALSE(esam::io::image_header_size((d / "short.png").string()).has_value());
  EXPECT_EQ(esam::io::read_image((d / "a.png").string(), cv::IMREAD_UNCHANGED).cols, 53);
  fs::remove_all(d);
}

TEST(IoLimits, ImagesOverTheLimitAreRefusedFromTheHeader) {
  const fs::path d = temp_dir("huge");
  write_bytes(d / "huge.png", png_header(20000, 10000));  // 200 megapixels
  write_bytes(d / "huge.jpg", jpeg_header(16000, 12500));
  for (const char* name : {"huge.png", "huge.jpg"}) {
    SCOPED_TRACE(name);
    const std::string msg = error_of([&] { esam::io::read_image((d / name).string(), cv::IMREAD_UNCHANGED); });
    EXPECT_NE(msg.find(name), std::string::npos) << msg;
    EXPECT_NE(msg.find("200.0 megapixels"), std::string::npos) << msg;
  }
  fs::remove_all(d);
}

TEST(IoLimits, AHugeImageInARecordingStopsTheRunWithAClearError) {
  esam::test::TinyRecording rec("huge_image");
  write_bytes(rec.dir / "color" / "1.png", png_header(20000, 10000));
  const auto r = esam::test::run_esam(rec.run_args("--masks segmenter"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("esam: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("1.png"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("megapixels"), std::string::npos) << r.output;
}

// A TUM recording listing 100,000 frames (all the same two images): opening and associating it is fast, and
// a run over a few of them works; the work is bounded by the frames run, not the frames listed.
TEST(IoLimits, ARecordingListingAHundredThousandFrames) {
  esam::test::TinyRecording images("tum_images", 1);
  const fs::path d = temp_dir("tum100k");
  fs::copy_file(images.dir / "color" / "0.png", d / "rgb.png");
  fs::copy_file(images.dir / "depth" / "0.png", d / "depth.png");
  {
    std::ofstream rgb(d / "rgb.txt"), depth(d / "depth.txt"), gt(d / "groundtruth.txt");
    rgb << "# timestamp filename\n", depth << "# timestamp filename\n", gt << "# timestamp tx ty tz qx qy qz qw\n";
    for (int i = 0; i < 100000; ++i) {
      const double t = 1000 + 0.04 * i;
      char line[160];
      std::snprintf(line, sizeof line, "%.4f rgb.png\n", t + 0.003), rgb << line;
      std::snprintf(line, sizeof line, "%.4f depth.png\n", t), depth << line;
      std::snprintf(line, sizeof line, "%.4f %.4f 0 1.2 1 0 0 0\n", t - 0.004, 0.0001 * i), gt << line;
    }
  }
  const auto t0 = std::chrono::steady_clock::now();
  esam::io::SequenceOptions so;
  so.format = "tum";
  so.intrinsics = esam::io::Intrinsics{60, 60, 40, 30};
  const esam::io::Sequence seq = esam::io::open_sequence(d.string(), so);
  const double open_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(seq.frames.size(), 100000u);
  EXPECT_NEAR(seq.frames[12345].pose[3], 0.0001 * 12345, 1e-12);  // each depth frame takes its own (nearest) pose
  EXPECT_LT(open_s, 30.0) << "association must not be quadratic in the frames listed";
  const auto r = esam::test::run_esam("run " + d.string() + " --format tum --intrinsics 60,60,40,30 --out " +
                                      (d / "out").string() + " --points 500 --every 25000 --masks segmenter");
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("4 of 4 frames merged"), std::string::npos) << r.output;
  fs::remove_all(d);
}

// A malformed number in a TUM ground-truth line is an error naming the file, not an escaped exception.
TEST(IoLimits, MalformedTumPoseNumberNamesTheFile) {
  esam::test::TinyRecording images("tum_bad", 1);
  const fs::path d = temp_dir("tumbad");
  fs::copy_file(images.dir / "color" / "0.png", d / "rgb.png");
  fs::copy_file(images.dir / "depth" / "0.png", d / "depth.png");
  std::ofstream(d / "rgb.txt") << "1.0 rgb.png\n";
  std::ofstream(d / "depth.txt") << "1.0 depth.png\n";
  std::ofstream(d / "groundtruth.txt") << "1.0 0 0 1.2 1 0 0 zero\n";
  esam::io::SequenceOptions so;
  so.format = "tum";
  const std::string msg = error_of([&] { esam::io::open_sequence(d.string(), so); });
  EXPECT_NE(msg.find("groundtruth.txt"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'zero' is not a finite number"), std::string::npos) << msg;
  fs::remove_all(d);
}

// A scene whose map and instances outgrow --max-state-gib stops the run with a clear error, after writing the
// frames so far as a partial result (nothing computed is lost).
TEST(IoLimits, AStateOverTheLimitStopsWithAPartialResult) {
  esam::test::TinyRecording rec("state_limit", 5);
  const auto r = esam::test::run_esam(rec.run_args("--masks segmenter --max-state-gib 0.000001"));
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("esam: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("more than --max-state-gib"), std::string::npos) << r.output;
  std::ifstream f(rec.out() + "/summary.json");
  const auto summary = nlohmann::json::parse(f);
  EXPECT_TRUE(summary["partial"].get<bool>());
  EXPECT_EQ(summary["frames"]["processed"].get<size_t>(), 1u);
  const auto bad = esam::test::run_esam(rec.run_args("--max-state-gib -1"));
  EXPECT_NE(bad.output.find("--max-state-gib"), std::string::npos) << bad.output;
}
