// Splits (many scenes in one folder): ESAM's processed split (data/scannet200-mv: points/<scene>/, …) and
// a folder of recordings; listing the scenes, opening one, and a clear error for each kind of bad root.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "io/processed.h"
#include "io/sequence.h"
#include "kernel_expect.h"
#include "test_pipeline_util.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::error_of;

namespace {

// Frame `i` of `scene` in a processed split: 3 points, all of superpoint 0, optionally with GT.
void write_processed_frame(const fs::path& root, const std::string& scene, int i, bool gt) {
  const std::string file = std::to_string(i) + ".bin";
  const std::vector<float> rows{0, 0, 0, 10, 20, 30, 1, 0, 0, 40, 50, 60, 0, 1, float(i), 70, 80, 90};
  test::write_binary(root / "points" / scene / file, rows);
  test::write_binary(root / "super_points" / scene / file, std::vector<int64_t>(3, 0));
  if (!gt) return;
  test::write_binary(root / "instance_mask" / scene / file, std::vector<int64_t>{1, 1, 2});
  test::write_binary(root / "semantic_mask" / scene / file, std::vector<int64_t>{5, 5, 7});
}

void add_processed_scene(const fs::path& root, const std::string& scene, int frames, bool gt) {
  fs::create_directories(root / "points" / scene);
  fs::create_directories(root / "super_points" / scene);
  if (gt)
    for (const char* sub : {"instance_mask", "semantic_mask"}) fs::create_directories(root / sub / scene);
  for (int i = 0; i < frames; ++i) write_processed_frame(root, scene, i, gt);
}

// Three scenes, listed out of order; scene0000_00 has no GT folders.
fs::path processed_split(const std::string& name) {
  const fs::path root = test::fresh_dir("split_" + name);
  add_processed_scene(root, "scene0002_00", 3, true);
  add_processed_scene(root, "scene0000_00", 1, false);
  add_processed_scene(root, "scene0001_00", 2, true);
  return root;
}

// A tiny esam-layout recording of `frames` 4×3 frames.
void add_esam_recording(const fs::path& dir, int frames) {
  for (const char* sub : {"color", "depth", "pose"}) fs::create_directories(dir / sub);
  test::write_text_file(dir / "intrinsic.txt", "5 0 2\n0 5 1.5\n0 0 1\n");
  for (int i = 0; i < frames; ++i) {
    const std::string n = std::to_string(i);
    cv::imwrite((dir / "depth" / (n + ".png")).string(), cv::Mat(3, 4, CV_16UC1, cv::Scalar(1000)));
    cv::imwrite((dir / "color" / (n + ".png")).string(), cv::Mat(3, 4, CV_8UC3, cv::Scalar(1, 2, 3)));
    test::write_text_file(dir / "pose" / (n + ".txt"), "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  }
}

io::Sequence open_scene(const fs::path& root, const std::string& scene) {
  io::SequenceOptions o;
  o.scene = scene;
  return io::open_sequence(root.string(), o);
}

std::string scene_error(const fs::path& root, const std::string& scene) {
  return error_of([&] { open_scene(root, scene); });
}

}  // namespace

TEST(IoSplit, ProcessedSplitListsAndOpensEachScene) {
  const fs::path root = processed_split("ok");
  const std::vector<std::string> want{"scene0000_00", "scene0001_00", "scene0002_00"};
  EXPECT_EQ(io::list_scenes(root.string()), want);

  const io::Sequence s2 = open_scene(root, "scene0002_00");
  EXPECT_EQ(s2.format, "processed");
  EXPECT_EQ(s2.scene, "scene0002_00");
  EXPECT_EQ(s2.dir, root.string());
  ASSERT_EQ(s2.frames.size(), 3u);
  EXPECT_EQ(s2.frames[2].points, (root / "points" / "scene0002_00" / "2.bin").string());
  EXPECT_EQ(s2.frames[2].super_points, (root / "super_points" / "scene0002_00" / "2.bin").string());
  EXPECT_EQ(s2.frames[2].instance_mask, (root / "instance_mask" / "scene0002_00" / "2.bin").string());
  EXPECT_EQ(s2.frames[2].semantic_mask, (root / "semantic_mask" / "scene0002_00" / "2.bin").string());
  const io::ProcessedFrame f = io::read_processed_frame(s2.frames[2]);
  EXPECT_EQ(f.points.size(), 3u);
  EXPECT_EQ(f.points.xyz[8], 2.0f);
  EXPECT_EQ(f.instance, (std::vector<int64_t>{1, 1, 2}));
  EXPECT_EQ(f.semantic, (std::vector<int64_t>{5, 5, 7}));

  EXPECT_EQ(open_scene(root, "scene0001_00").frames.size(), 2u);
  const io::Sequence s0 = open_scene(root, "scene0000_00");  // no GT folders of its own: no GT
  ASSERT_EQ(s0.frames.size(), 1u);
  EXPECT_EQ(s0.frames[0].instance_mask, "");
  EXPECT_EQ(s0.frames[0].semantic_mask, "");
  EXPECT_TRUE(io::read_processed_frame(s0.frames[0]).instance.empty());

  io::SequenceOptions first_two;  // the frame selection applies to a scene as to a recording
  first_two.scene = "scene0002_00";
  first_two.max_frames = 2;
  EXPECT_EQ(io::open_sequence(root.string(), first_two).frames.size(), 2u);
}

TEST(IoSplit, ProcessedSplitErrorsNameTheSceneAndFolder) {
  const fs::path root = processed_split("bad");
  // Without a scene the processed reader explains the split.
  std::string e = error_of([&] { io::open_sequence(root.string()); });
  EXPECT_NE(e.find((root / "points").string()), std::string::npos) << e;
  EXPECT_NE(e.find("a split of 3 scenes: choose one or more with --scenes (first: scene0000_00)"), std::string::npos)
      << e;

  e = scene_error(root, "scene0009_00");
  EXPECT_NE(e.find(root.string()), std::string::npos) << e;
  EXPECT_NE(e.find("has no scene 'scene0009_00'"), std::string::npos) << e;

  io::SequenceOptions wrong_format;
  wrong_format.scene = "scene0001_00";
  wrong_format.format = "esam";
  e = error_of([&] { io::open_sequence(root.string(), wrong_format); });
  EXPECT_NE(e.find("--format"), std::string::npos) << e;

  // A GT folder present for the scene must hold every frame.
  fs::remove(root / "instance_mask" / "scene0001_00" / "1.bin");
  e = scene_error(root, "scene0001_00");
  EXPECT_NE(e.find((root / "instance_mask" / "scene0001_00" / "1.bin").string() + ": missing"), std::string::npos) << e;

  // A scene folder without frames.
  fs::create_directories(root / "points" / "scene0004_00");
  fs::create_directories(root / "super_points" / "scene0004_00");
  e = scene_error(root, "scene0004_00");
  EXPECT_NE(e.find((root / "points" / "scene0004_00").string() + ": no frames found"), std::string::npos) << e;

  // A scene with points but no superpoints folder.
  fs::create_directories(root / "points" / "scene0003_00");
  const std::string missing = (root / "super_points" / "scene0003_00").string();
  e = error_of([&] { io::list_scenes(root.string()); });
  EXPECT_NE(e.find(missing + ": missing folder"), std::string::npos) << e;
  EXPECT_NE(scene_error(root, "scene0000_00").find(missing), std::string::npos);
}

TEST(IoSplit, FolderOfRecordings) {
  const fs::path root = test::fresh_dir("split_recordings");
  add_esam_recording(root / "rec_b", 2);
  add_esam_recording(root / "rec_a", 3);
  fs::create_directories(root / "notes");  // not a recording: ignored
  test::write_text_file(root / "README.txt", "two recordings");
  EXPECT_EQ(io::list_scenes(root.string()), (std::vector<std::string>{"rec_a", "rec_b"}));

  const io::Sequence a = open_scene(root, "rec_a");
  EXPECT_EQ(a.format, "esam");
  EXPECT_EQ(a.scene, "rec_a");
  EXPECT_EQ(a.dir, (root / "rec_a").string());
  EXPECT_EQ(a.frames.size(), 3u);
  EXPECT_EQ(a.frames[0].depth, (root / "rec_a" / "depth" / "0.png").string());
  EXPECT_EQ(open_scene(root, "rec_b").frames.size(), 2u);

  // A single recording is named after its folder.
  EXPECT_EQ(io::open_sequence((root / "rec_b").string()).scene, "rec_b");
  EXPECT_EQ(io::open_sequence((root / "rec_b").string() + "/").scene, "rec_b");

  for (const std::string scene : {"notes", "rec_c", "../split_recordings"}) {
    const std::string e = scene_error(root, scene);
    EXPECT_NE(e.find(root.string() + ": has no scene '" + scene + "'"), std::string::npos) << e;
    EXPECT_NE(e.find("a split of 2 scenes, first: rec_a"), std::string::npos) << e;
  }
}

TEST(IoSplit, RootsThatAreNoSplit) {
  EXPECT_NE(error_of([] { io::list_scenes("/nonexistent/split"); }).find("/nonexistent/split: no such folder"),
            std::string::npos);
  EXPECT_NE(error_of([] { open_scene("/nonexistent/split", "a"); }).find("no such folder"), std::string::npos);

  const fs::path rec = test::fresh_dir("split_one_recording");
  add_esam_recording(rec, 1);
  std::string e = error_of([&] { io::list_scenes(rec.string()); });
  EXPECT_NE(e.find(rec.string() + ": is one recording, not a split of scenes"), std::string::npos) << e;
  e = scene_error(rec, "color");
  EXPECT_NE(e.find(rec.string() + ": is one recording, not a split of scenes"), std::string::npos) << e;

  const fs::path one_processed = test::fresh_dir("split_one_processed");
  add_processed_scene(one_processed / "tmp", "x", 1, false);  // build the files, then lift them one level up
  fs::rename(one_processed / "tmp" / "points" / "x", one_processed / "points");
  fs::rename(one_processed / "tmp" / "super_points" / "x", one_processed / "super_points");
  EXPECT_EQ(io::open_sequence(one_processed.string()).frames.size(), 1u);
  EXPECT_NE(error_of([&] { io::list_scenes(one_processed.string()); }).find("is one recording"), std::string::npos);

  const fs::path nothing = test::fresh_dir("split_nothing");
  fs::create_directories(nothing / "empty_folder");
  e = error_of([&] { io::list_scenes(nothing.string()); });
  EXPECT_NE(e.find(nothing.string() + ": no scenes found"), std::string::npos) << e;
  e = scene_error(nothing, "empty_folder");
  EXPECT_NE(e.find("has no scene 'empty_folder'"), std::string::npos) << e;
}
