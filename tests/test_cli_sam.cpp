// `esam sam` and `esam run --masks sam` as a user meets them, with the tiny random-weights SAM of
// tests/fixtures/sam_tiny (the real weights are not needed): mask folders in the layout `esam run`
// reads, overlays, the .npy dumps with their documented shapes, several selections from one decode,
// and clear errors for bad images and weights.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_util.h"
#include "model/npy.h"

namespace fs = std::filesystem;
using esam::test::run_esam;

namespace {

const std::string kTiny = (fs::path(ESAM_TEST_SOURCE_DIR) / "fixtures" / "sam_tiny" / "weights.safetensors").string();

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& tag) {
    path = fs::temp_directory_path() / ("esam_cli_sam_" + tag + "_" + std::to_string(::getpid()));
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string operator/(const std::string& s) const { return (path / s).string(); }
};

std::vector<int64_t> npy_shape(const std::string& p) { return esam::model::read_npy(p).shape; }

}  // namespace

TEST(CliSam, ImageGivesMasksOverlayAndDumps) {
  TempDir t("image");
  cv::Mat img(90, 120, CV_8UC3);
  cv::randu(img, 0, 255);
  cv::rectangle(img, {20, 20}, {70, 60}, {30, 200, 90}, -1);
  ASSERT_TRUE(cv::imwrite(t / "room.png", img));
  auto r = run_esam("sam " + (t / "room.png") + " --out " + (t / "masks") + " --dump " + (t / "dump") +
                    " --sam-weights " + kTiny + " --sam-prompts grid --points-per-side 4");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::is_directory(t / "masks/room")) << r.output;
  EXPECT_TRUE(fs::exists(t / "masks/overlays/room.png"));
  std::ifstream js(t / "masks/room.json");
  const auto j = nlohmann::json::parse(js);
  EXPECT_EQ(j["prompts"].size(), 16u);
  EXPECT_EQ(j["stats"]["candidates"].get<int>(), 48);
  EXPECT_EQ(j["masks"].size(),
            size_t(std::distance(fs::directory_iterator(t / "masks/room"), fs::directory_iterator{})));
  EXPECT_EQ(npy_shape(t / "dump/input.npy"), (std::vector<int64_t>{3, 128, 128}));
  EXPECT_EQ(npy_shape(t / "dump/image_embedding.npy"), (std::vector<int64_t>{32, 8, 8}));
  EXPECT_EQ(npy_shape(t / "dump/prompts.npy"), (std::vector<int64_t>{16, 2}));
  EXPECT_EQ(npy_shape(t / "dump/low_res_logits.npy"), (std::vector<int64_t>{16, 3, 32, 32}));
  EXPECT_EQ(npy_shape(t / "dump/iou_predictions.npy"), (std::vector<int64_t>{16, 3}));
  // Prompts are in original pixels: the grid's first point is at (0.5 / 4) of the width and height.
  const auto xy = esam::model::read_npy(t / "dump/prompts.npy").as_f32();
  EXPECT_FLOAT_EQ(xy[0], 120.f / 8);
  EXPECT_FLOAT_EQ(xy[1], 90.f / 8);
}

TEST(CliSam, RecordingVariantsFeedEsamRun) {
  TempDir t("rec");
  auto r = run_esam("synth --out " + (t / "scene") + " --seed 3 --preset small --frames 2");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_esam("sam " + (t / "scene") + " --out " + (t / "sam") + " --sam-weights " + kTiny +
               " --variants whole,sam+cut@0.9");
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* v : {"whole", "sam+cut@0.9"})
    for (const char* f : {"0", "1"}) EXPECT_TRUE(fs::is_directory(t / (std::string("sam/") + v + "/" + f))) << v << f;
  r = run_esam("run " + (t / "scene") + " --masks " + (t / "sam/whole") + " --out " + (t / "run_folder"));
  EXPECT_EQ(r.code, 0) << r.output;
  r = run_esam("run " + (t / "scene") + " --masks sam --sam-weights " + kTiny + " --sam-policy sam --out " +
               (t / "run_sam"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("masks: sam (sam policy, segment prompts, depth cut)"), std::string::npos) << r.output;
  r = run_esam("eval --masks " + (t / "sam/whole") + " --gt " + (t / "scene"));
  EXPECT_EQ(r.code, 0) << r.output;
}

TEST(CliSam, BadInputsGiveClearErrors) {
  TempDir t("bad");
  auto r = run_esam("sam " + (t / "none.png") + " --out " + (t / "o") + " --sam-weights " + kTiny);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("cannot read the image"), std::string::npos) << r.output;
  cv::Mat tiny(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_TRUE(cv::imwrite(t / "tiny.png", tiny));
  r = run_esam("sam " + (t / "tiny.png") + " --out " + (t / "o") + " --sam-weights " + kTiny);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("at least 8x8"), std::string::npos) << r.output;
  { std::ofstream(t / "empty.png") << ""; }
  r = run_esam("sam " + (t / "empty.png") + " --out " + (t / "o") + " --sam-weights " + kTiny);
  EXPECT_NE(r.output.find("cannot read the image"), std::string::npos) << r.output;
  cv::Mat ok(40, 40, CV_8UC3, cv::Scalar(10, 200, 30));
  ASSERT_TRUE(cv::imwrite(t / "ok.png", ok));
  r = run_esam("sam " + (t / "ok.png") + " --out " + (t / "o") + " --sam-weights " + (t / "missing.safetensors"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("missing.safetensors"), std::string::npos) << r.output;
  const std::string esam_weights =
      (fs::path(ESAM_TEST_SOURCE_DIR) / "fixtures" / "model_tiny" / "weights.safetensors").string();
  r = run_esam("sam " + (t / "ok.png") + " --out " + (t / "o") + " --sam-weights " + esam_weights);
  EXPECT_NE(r.output.find("esam-vk-sam"), std::string::npos) << r.output;
  r = run_esam("sam " + (t / "ok.png") + " --out " + (t / "o") + " --sam-weights " + kTiny + " --sam-policy best");
  EXPECT_NE(r.output.find("best"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(t / "o/ok")) << "a failed run left masks behind";
  r = run_esam("sam " + (t / "ok.png") + " --out " + (t / "o") + " --sam-weights " + kTiny + " --variants whole@high");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("POLICY[+cut][@STABILITY]"), std::string::npos) << r.output;
  // --masks sam without installed weights names what to do.
  r = run_esam("synth --out " + (t / "scene") + " --seed 4 --preset small --frames 1");
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_esam("run " + (t / "scene") + " --masks sam --sam-weights " + (t / "nope.safetensors") + " --out " +
               (t / "r"));
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("nope.safetensors"), std::string::npos) << r.output;
}
