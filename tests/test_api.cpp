// The public API (include/esam/*.h, libesam_vk.so) as a user program meets it: frames pushed from memory
// and from a recording give the same scene, label images and mask stacks are the same masks, colour of
// another size is resized with a notice, and every bad input is a clean esam::Error.
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/esam_vk.h"
#include "harness.h"
#include "kernel_expect.h"

namespace fs = std::filesystem;

namespace {

const int W = 80, H = 60;

// A camera 1.2 m above a floor looking down, moving 5 cm per frame, a 0.3 m box under it; two masks per
// frame (the box and the floor).
struct MemoryFrame {
  std::vector<uint8_t> color;
  std::vector<uint16_t> depth;
  std::vector<uint8_t> masks;
  std::vector<int32_t> labels;
  esam::Frame frame;
  explicit MemoryFrame(int t) : color(3 * W * H), depth(W * H), masks(2 * W * H), labels(W * H) {
    for (int v = 0; v < H; ++v)
      for (int u = 0; u < W; ++u) {
        const size_t p = size_t(v) * W + u;
        const bool box = std::abs(u - W / 2 + 2 * t) < 15 && std::abs(v - H / 2) < 12;
        depth[p] = uint16_t(box ? 900 : 1200);
        color[3 * p] = box ? 200 : uint8_t(120 + u % 7), color[3 * p + 1] = box ? 40 : 140;
        color[3 * p + 2] = box ? 30 : uint8_t(100 + v % 5);
        masks[p] = box, masks[W * H + p] = !box;
        labels[p] = box ? 7 : 3;  // label 3 (the floor) sorts first, as mask 1 of the stack does not
      }
    frame.color = color.data(), frame.color_width = W, frame.color_height = H;
    frame.depth = depth.data(), frame.width = W, frame.height = H;
    frame.K = {60, 60, 40, 30};
    frame.pose = {1, 0, 0, 0.05 * t, 0, -1, 0, 0, 0, 0, -1, 1.2, 0, 0, 0, 1};
  }
};

esam::SessionConfig small_config() {
  esam::SessionConfig c;
  c.points = 800;
  return c;
}

void expect_same_scene(const esam::Session& a, const esam::Session& b) {
  const auto ia = a.instances(), ib = b.instances();
  ASSERT_EQ(ia.size(), ib.size());
  for (size_t i = 0; i < ia.size(); ++i) {
    EXPECT_EQ(ia[i].id, ib[i].id);
    EXPECT_EQ(ia[i].score, ib[i].score);
    EXPECT_EQ(ia[i].points, ib[i].points);
  }
  EXPECT_EQ(a.scene().xyz, b.scene().xyz);
  EXPECT_EQ(a.scene().instance, b.scene().instance);
}

// The same frames written as an esam-layout recording with a mask folder (one label PNG per frame).
struct RecordingOnDisk {
  fs::path dir = fs::temp_directory_path() / ("esam_api_rec_" + std::to_string(::getpid()));
  explicit RecordingOnDisk(int frames) {
    fs::remove_all(dir);
    for (const char* sub : {"color", "depth", "pose", "masks"}) fs::create_directories(dir / sub);
    for (int t = 0; t < frames; ++t) {
      MemoryFrame f(t);
      cv::Mat rgb(H, W, CV_8UC3, f.color.data()), bgr;
      cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
      const std::string name = std::to_string(t);
      cv::imwrite((dir / "color" / (name + ".png")).string(), bgr);
      cv::imwrite((dir / "depth" / (name + ".png")).string(), cv::Mat(H, W, CV_16UC1, f.depth.data()));
      cv::Mat labels(H, W, CV_16UC1);
      for (int p = 0; p < W * H; ++p) labels.at<uint16_t>(p / W, p % W) = uint16_t(f.labels[size_t(p)]);
      cv::imwrite((dir / "masks" / (name + ".png")).string(), labels);
      std::ofstream(dir / "pose" / (name + ".txt")) << "1 0 0 " << 0.05 * t << "\n0 -1 0 0\n0 0 -1 1.2\n0 0 0 1\n";
    }
    std::ofstream(dir / "intrinsic.txt") << "60 0 40\n0 60 30\n0 0 1\n";
  }
  ~RecordingOnDisk() { fs::remove_all(dir); }
};

}  // namespace

TEST(Api, ListsDevicesAndVersion) {
  const auto devices = esam::list_devices();
  ASSERT_FALSE(devices.empty());
  EXPECT_FALSE(devices[0].name.empty());
  EXPECT_EQ(std::string(esam::library_version()), ESAM_VK_VERSION_STRING);
}

TEST(Api, LabelImageAndMaskStackGiveTheSameScene) {
  esam::Session stack(small_config()), labels(small_config());
  for (int t = 0; t < 3; ++t) {
    MemoryFrame f(t);
    f.frame.masks = f.masks.data(), f.frame.num_masks = 2;
    const esam::FrameReport r = stack.push(f.frame);
    EXPECT_FALSE(r.skipped);
    EXPECT_EQ(r.masks, 2u);
    f.frame.masks = nullptr, f.frame.num_masks = 0, f.frame.mask_labels = f.labels.data();
    labels.push(f.frame);
  }
  EXPECT_GT(stack.instances().size(), 0u);
  expect_same_scene(stack, labels);
}

TEST(Api, RecordingPushAndMemoryFramesAgreeWithTheRecordedFrames) {
  RecordingOnDisk disk(3);
  esam::RecordingOptions ro;
  ro.masks = (disk.dir / "masks").string();
  const esam::Recording rec(disk.dir.string(), ro);
  ASSERT_EQ(rec.size(), 3u);
  EXPECT_EQ(rec.format(), "esam");
  esam::Session from_files(small_config()), from_memory(small_config()), from_views(small_config());
  for (size_t i = 0; i < rec.size(); ++i) {
    from_files.push(rec, i);
    MemoryFrame f(static_cast<int>(i));
    f.frame.mask_labels = f.labels.data();
    from_memory.push(f.frame);
    const esam::RecordedFrame recorded = rec.frame(i);
    EXPECT_EQ(recorded.color, f.color);
    EXPECT_EQ(recorded.depth, f.depth);
    EXPECT_EQ(recorded.num_masks, 2);
    from_views.push(recorded.view());
  }
  expect_same_scene(from_files, from_memory);
  expect_same_scene(from_files, from_views);
  // The run folder as `esam run` writes it.
  const fs::path out = disk.dir / "out";
  from_files.write(out.string());
  for (const char* file :
       {"instances.json", "points.bin", "instance_points.bin", "instances.ply", "render.png", "summary.json"})
    EXPECT_TRUE(fs::exists(out / file)) << file;
}

TEST(Api, ColourOfAnotherSizeIsResizedWithANotice) {
  MemoryFrame f(0);
  cv::Mat small(H, W, CV_8UC3, f.color.data()), big;
  cv::resize(small, big, cv::Size(2 * W, 2 * H), 0, 0, cv::INTER_NEAREST);
  f.frame.color = big.data, f.frame.color_width = 2 * W, f.frame.color_height = 2 * H;
  esam::Session s(small_config());
  const esam::FrameReport r = s.push(f.frame);
  ASSERT_EQ(r.notices.size(), 1u);
  EXPECT_EQ(r.notices[0], "colour 160x120 resized to the depth's 80x60");
  f.frame.color_width = 2 * W, f.frame.color_height = H;  // 8:3 against 4:3
  esam::test::expect_error([&] { s.push(f.frame); }, "aspect ratio");
}

TEST(Api, NonFinitePoseAndEmptyDepthAreSkippedNotErrors) {
  MemoryFrame f(0);
  f.frame.pose[3] = std::nan("");
  esam::Session s(small_config());
  const esam::FrameReport r = s.push(f.frame);
  EXPECT_TRUE(r.skipped);
  EXPECT_NE(r.skip_reason.find("pose"), std::string::npos) << r.skip_reason;
  EXPECT_EQ(s.frames_merged(), 0u);
  MemoryFrame dropout(1);  // a sensor dropout: no depth reading at all
  std::fill(dropout.depth.begin(), dropout.depth.end(), 0);
  const esam::FrameReport d = s.push(dropout.frame);
  EXPECT_TRUE(d.skipped);
  EXPECT_NE(d.skip_reason.find("valid"), std::string::npos) << d.skip_reason;
  EXPECT_EQ(s.frames_merged(), 0u);
  esam::test::expect_error([&] { s.write((fs::temp_directory_path() / "esam_api_never").string()); },
                           "no frame has been merged");
}

TEST(Api, BadFramesAreCleanErrorsAndChangeNothing) {
  esam::Session s(small_config());
  MemoryFrame good(0);
  s.push(good.frame);
  const auto before = s.instances();
  auto expect_refused = [&](auto&& edit, const std::string& says) {
    MemoryFrame f(1);
    edit(f);
    esam::test::expect_error([&] { s.push(f.frame); }, says);
  };
  expect_refused([](MemoryFrame& f) { f.frame.depth = nullptr; }, "no depth image");
  expect_refused([](MemoryFrame& f) { f.frame.width = 0; }, "depth size 0x60 is not positive");
  expect_refused([](MemoryFrame& f) { f.frame.width = 1 << 14, f.frame.height = 1 << 14; },
                 "larger than 64 megapixels");
  expect_refused([](MemoryFrame& f) { f.frame.K.fx = 0; }, "focal lengths");
  expect_refused([](MemoryFrame& f) { f.frame.depth_scale = -1; }, "depth_scale");
  expect_refused(
      [](MemoryFrame& f) {
        f.frame.masks = f.masks.data(), f.frame.num_masks = 2, f.frame.mask_labels = f.labels.data();
      },
      "not both");
  expect_refused([](MemoryFrame& f) { f.frame.num_masks = 2; }, "num_masks is 2 but masks is null");
  expect_refused([](MemoryFrame& f) { f.labels[5] = -1, f.frame.mask_labels = f.labels.data(); }, "negative label");
  EXPECT_EQ(s.frames_pushed(), 1u);
  const auto after = s.instances();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < after.size(); ++i) EXPECT_EQ(after[i].points, before[i].points);
}

TEST(Api, BadConfigurationsAndFilesNameTheProblem) {
  esam::SessionConfig c;
  c.masks = "fastsam";
  esam::test::expect_error([&] { esam::Session s(c); }, "SessionConfig::masks: unknown mask source 'fastsam'");
  c = {};
  c.merge = "learned";
  esam::test::expect_error([&] { esam::Session s(c); }, "SessionConfig::merge");
  const fs::path corrupt =
      fs::temp_directory_path() / ("esam_api_corrupt_" + std::to_string(::getpid()) + ".safetensors");
  std::ofstream(corrupt) << "this is not a safetensors file at all";
  esam::Session s;
  esam::test::expect_error([&] { s.load_weights(corrupt.string()); }, corrupt.string());
  esam::test::expect_error([&] { s.load_weights("/no/such/weights.safetensors"); }, "/no/such/weights.safetensors");
  EXPECT_EQ(s.segmenter(), "geometric (superpoints as instances)");  // unchanged after the failed loads
  fs::remove(corrupt);
  esam::test::expect_error([] { esam::Recording r("/no/such/recording"); }, "/no/such/recording: no such folder");
  esam::test::expect_error([] { esam::Recording::scenes("/no/such/split"); }, "/no/such/split");
}

TEST(Api, LearnedNetworkThroughTheSession) {
  esam::Session s(small_config());
  s.load_weights(std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors");
  EXPECT_EQ(s.segmenter().rfind("learned (", 0), 0u) << s.segmenter();
  EXPECT_FALSE(s.device_name().empty());
  for (int t = 0; t < 2; ++t) {
    MemoryFrame f(t);
    f.frame.masks = f.masks.data(), f.frame.num_masks = 2;
    EXPECT_FALSE(s.push(f.frame).skipped);
  }
  EXPECT_EQ(s.frames_merged(), 2u);
  s.reset();
  EXPECT_EQ(s.frames_pushed(), 0u);
  EXPECT_TRUE(s.instances().empty());
}
