// `esam convert --to processed` (io/processed_writer.h): a small esam synth scene converted to ESAM's
// processed layout reads back frame by frame exactly as `esam run` prepared it, runs to the same
// instances, and its ground truth loads as the same partition of the same vertices; bad inputs and an
// occupied destination give clear errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "eval/gt_loader.h"
#include "io/processed_writer.h"
#include "io/sequence.h"
#include "kernel_expect.h"
#include "output/run_files.h"
#include "pipeline/frame_input.h"
#include "pipeline/mask_source.h"
#include "test_pipeline_util.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::run_esam;

namespace {

constexpr size_t kPoints = 800;
constexpr uint64_t kSeed = 5;

fs::path work_dir_path() { return fs::temp_directory_path() / ("esam_convert_" + std::to_string(::getpid())); }

// The suite's scratch folder, created on first use and removed when the test program ends.
fs::path work_dir() {
  static const fs::path d = [] {
    const fs::path p = work_dir_path();
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return d;
}

struct RemoveWorkDir : ::testing::Environment {
  void TearDown() override { fs::remove_all(work_dir_path()); }
};
[[maybe_unused]] ::testing::Environment* const remove_work_dir = ::testing::AddGlobalTestEnvironment(new RemoveWorkDir);

// One small synthetic scene shared by the suite (written on first use).
const fs::path& synth_scene() {
  static const fs::path scene = [] {
    const fs::path p = work_dir() / "room";
    const auto r = run_esam("synth --out " + p.string() + " --seed 2 --preset small --frames 3");
    EXPECT_EQ(r.code, 0) << r.output;
    return p;
  }();
  return scene;
}

std::string oracle_masks() { return (synth_scene() / "masks" / "oracle").string(); }

std::string convert_args(const fs::path& input, const fs::path& root, const std::string& extra = "") {
  return "convert " + input.string() + " --to processed --out " + root.string() + " --points " +
         std::to_string(kPoints) + " --seed " + std::to_string(kSeed) + " " + extra;
}

fs::path fresh_root(const std::string& name) {
  const fs::path root = work_dir() / name;
  fs::remove_all(root);
  return root;
}

void expect_failure(const test::CliResult& r, const std::string& names, const std::string& says) {
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("esam: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(names), std::string::npos) << "message should name " << names << ":\n" << r.output;
  EXPECT_NE(r.output.find(says), std::string::npos) << "message should say " << says << ":\n" << r.output;
}

// A copy of the synthetic scene to damage.
fs::path scene_copy(const std::string& name) {
  const fs::path d = work_dir() / name;
  fs::remove_all(d);
  fs::copy(synth_scene(), d, fs::copy_options::recursive);
  return d;
}

void expect_same_input(const model::FrameInput& got, const model::FrameInput& want, const std::string& frame) {
  EXPECT_EQ(got.xyz, want.xyz) << frame;  // float vectors compared exactly
  EXPECT_EQ(got.rgb, want.rgb) << frame;
  EXPECT_EQ(got.superpoints, want.superpoints) << frame;
  EXPECT_EQ(got.num_superpoints, want.num_superpoints) << frame;
  EXPECT_EQ(got.frame_index, want.frame_index) << frame;
}

// Thing instances as sets of vertices, keyed by their smallest vertex (layout-independent).
std::map<size_t, std::set<size_t>> thing_partition(const eval::GroundTruth& gt) {
  std::map<uint32_t, std::set<size_t>> by_id;
  for (size_t v = 0; v < gt.gt_ids.size(); ++v)
    if (gt.gt_ids[v] != 0) by_id[gt.gt_ids[v]].insert(v);
  std::map<size_t, std::set<size_t>> out;
  for (auto& [id, vertices] : by_id) out[*vertices.begin()] = std::move(vertices);
  return out;
}

}  // namespace

// Every written frame, read through prepare_processed_frame, is the FrameInput prepare_sequence_frame
// gives for the recording with the same points, seed and masks — bit for bit.
TEST(ConvertProcessed, FramesReadBackExactlyAsPrepared) {
  for (const std::string masks : {oracle_masks(), std::string("segmenter")}) {
    const fs::path root = fresh_root("exact");
    const auto r = run_esam(convert_args(synth_scene(), root, "--masks " + masks));
    ASSERT_EQ(r.code, 0) << r.output;
    EXPECT_NE(r.output.find("frame 3/3"), std::string::npos) << r.output;  // progress per frame

    const io::Sequence rec = io::open_sequence(synth_scene().string());
    const io::Sequence copy = io::open_sequence(root.string(), {.scene = "room"});
    ASSERT_EQ(copy.format, "processed");
    ASSERT_EQ(copy.frames.size(), rec.frames.size());
    const auto source = pipeline::open_mask_source(masks, rec);
    pipeline::FrameOptions fo;
    fo.num_points = kPoints;
    fo.seed = kSeed;
    for (size_t i = 0; i < rec.frames.size(); ++i) {
      const pipeline::PreparedFrame want = pipeline::prepare_sequence_frame(rec, i, *source, fo);
      const pipeline::PreparedFrame got = pipeline::prepare_processed_frame(copy, i);
      ASSERT_FALSE(want.skipped);
      EXPECT_EQ(got.name, want.name);
      EXPECT_EQ(got.rgb255, want.rgb255) << want.name;
      expect_same_input(got.input, want.input, masks + " frame " + want.name);
    }
  }
}

// `esam run` of the recording and of its processed copy (geometric baseline) give the same map and the
// same instances: point lists, scores, boxes, frames.
TEST(ConvertProcessed, RunOfTheCopyMatchesRunOfTheRecording) {
  const fs::path root = fresh_root("run_root"), runs = fresh_root("run_out");
  const std::string common = " --points " + std::to_string(kPoints) + " --seed " + std::to_string(kSeed);
  auto r = run_esam(convert_args(synth_scene(), root, "--masks " + oracle_masks()));
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_esam("run " + synth_scene().string() + " --out " + (runs / "direct").string() + " --masks " + oracle_masks() +
               common);
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_esam("run " + root.string() + " --scenes all --out " + (runs / "split").string() + common);
  ASSERT_EQ(r.code, 0) << r.output;

  const output::Scene a = output::read_run_directory((runs / "direct").string());
  const output::Scene b = output::read_run_directory((runs / "split" / "room").string());
  EXPECT_EQ(a.points, b.points);  // same frames → same voxel map
  ASSERT_EQ(a.instances.size(), b.instances.size());
  EXPECT_GT(a.instances.size(), 2u);
  for (size_t k = 0; k < a.instances.size(); ++k) {
    const output::SceneInstance &x = a.instances[k], &y = b.instances[k];
    EXPECT_EQ(x.id, y.id) << k;
    EXPECT_EQ(x.score, y.score) << k;
    EXPECT_EQ(x.points, y.points) << k;
    EXPECT_EQ(x.box, y.box) << k;
    EXPECT_EQ(x.first_frame, y.first_frame) << k;
    EXPECT_EQ(x.last_frame, y.last_frame) << k;
    EXPECT_EQ(x.model_order, y.model_order) << k;
  }
  // Both evaluate, against the same ground-truth instances (the synthetic scene, the converted split).
  const fs::path direct_json = runs / "direct.json", split_json = runs / "split.json";
  r = run_esam("eval --pred " + (runs / "direct").string() + " --gt " + synth_scene().string() + " --json " +
               direct_json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  r = run_esam("eval --pred " + (runs / "split").string() + " --gt " + root.string() + " --scenes all --json " +
               split_json.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json ja = nlohmann::json::parse(std::ifstream(direct_json)),
                       jb = nlohmann::json::parse(std::ifstream(split_json));
  EXPECT_EQ(ja["gt_instances"], jb["gt_instances"]);
  ASSERT_EQ(jb["scenes"].size(), 1u);
  EXPECT_EQ(ja["num_vertices"], jb["scenes"][0]["num_vertices"]);
}

// The converted ground truth loads (ESAM processed layout) as the synthetic one does: same vertices,
// same segments, same void vertices, the same vertex sets per thing instance, one stand-in class per
// synthetic class.
TEST(ConvertProcessed, GroundTruthIsTheSamePartition) {
  const fs::path root = fresh_root("gt");
  const auto r = run_esam(convert_args(synth_scene(), root));
  ASSERT_EQ(r.code, 0) << r.output;
  const eval::GroundTruth syn = eval::load_ground_truth(synth_scene().string());
  eval::GtOptions go;
  go.scene = "room";
  const eval::GroundTruth pro = eval::load_ground_truth(root.string(), go);
  EXPECT_EQ(pro.layout, "processed");
  EXPECT_EQ(pro.vertices_xyz, syn.vertices_xyz);
  EXPECT_EQ(pro.segments, syn.segments);
  ASSERT_EQ(pro.gt_ids.size(), syn.gt_ids.size());
  std::map<uint32_t, uint32_t> class_of;  // synthetic class → stand-in class, must be one-to-one
  size_t things = 0;
  for (size_t v = 0; v < syn.gt_ids.size(); ++v) {
    ASSERT_EQ(pro.gt_ids[v] == 0, syn.gt_ids[v] == 0) << "vertex " << v;
    if (syn.gt_ids[v] == 0) continue;
    ++things;
    const auto [it, added] = class_of.emplace(syn.gt_ids[v] / 1000, pro.gt_ids[v] / 1000);
    EXPECT_EQ(it->second, pro.gt_ids[v] / 1000) << "vertex " << v;
  }
  EXPECT_GT(things, 0u);
  std::set<uint32_t> stand_ins;
  for (const auto& [s, p] : class_of) stand_ins.insert(p);
  EXPECT_EQ(stand_ins.size(), class_of.size());
  const auto a = thing_partition(syn), b = thing_partition(pro);
  EXPECT_GT(a.size(), 2u);
  EXPECT_EQ(a, b);
}

// Two scenes in one ROOT: run's split reader and eval's GT split reader both see exactly them, although
// points/ holds the per-frame folders and the reconstructed scenes side by side.
TEST(ConvertProcessed, SeveralScenesFormOneSplit) {
  const fs::path root = fresh_root("split");
  for (const char* name : {"alpha", "beta"}) {
    const auto r = run_esam(convert_args(synth_scene(), root, std::string("--max-frames 2 --scene ") + name));
    ASSERT_EQ(r.code, 0) << r.output;
  }
  const std::vector<std::string> want{"alpha", "beta"};
  EXPECT_EQ(io::list_scenes(root.string()), want);
  EXPECT_EQ(eval::list_gt_scenes(root.string()).scenes, want);
  EXPECT_EQ(io::open_sequence(root.string(), {.scene = "beta"}).frames.size(), 2u);
}

// --every / --max-frames pick the frames as esam run does, and a skipped frame is reported and not written.
TEST(ConvertProcessed, FrameSelectionAndSkippedFrames) {
  const fs::path rec = scene_copy("nanpose");
  test::write_text_file(rec / "pose" / "1.txt", "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  const fs::path root = fresh_root("nanpose_root");
  const auto r = run_esam(convert_args(rec, root));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: frame 1 skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote 2 of 3 frames"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(root / "points" / "nanpose" / "0.bin"));
  EXPECT_FALSE(fs::exists(root / "points" / "nanpose" / "1.bin"));
  EXPECT_FALSE(fs::exists(root / "super_points" / "nanpose" / "1.bin"));

  const fs::path every = fresh_root("every_root");
  ASSERT_EQ(run_esam(convert_args(synth_scene(), every, "--every 2")).code, 0);
  const io::Sequence s = io::open_sequence(every.string(), {.scene = "room"});
  ASSERT_EQ(s.frames.size(), 2u);
  EXPECT_EQ(s.frames[0].name, "0");
  EXPECT_EQ(s.frames[1].name, "2");
}

// TUM frames are named by timestamps, which the processed reader cannot order: they are written as
// 0..n−1 in recording order and still read back exactly as prepared.
TEST(ConvertProcessed, TumTimestampsAreNumberedInOrder) {
  const fs::path rec = fresh_root("tum");
  fs::create_directories(rec / "rgb"), fs::create_directories(rec / "depth");
  std::string rgb = "# color images\n", depth = "# depth maps\n", poses = "# tx ty tz qx qy qz qw\n";
  for (int i = 0; i < 3; ++i) {
    const std::string t = std::to_string(1.0 + 0.5 * i);  // "1.000000", "1.500000", "2.000000"
    fs::copy_file(synth_scene() / "color" / (std::to_string(i) + ".png"), rec / "rgb" / (t + ".png"));
    fs::copy_file(synth_scene() / "depth" / (std::to_string(i) + ".png"), rec / "depth" / (t + ".png"));
    rgb += t + " rgb/" + t + ".png\n";
    depth += t + " depth/" + t + ".png\n";
    poses += t + " " + std::to_string(0.1 * i) + " 0 1 0 0 0 1\n";
  }
  test::write_text_file(rec / "rgb.txt", rgb);
  test::write_text_file(rec / "depth.txt", depth);
  test::write_text_file(rec / "groundtruth.txt", poses);
  const std::string camera = "--intrinsics 200,200,160,120 --depth-scale 0.001";
  const fs::path root = fresh_root("tum_root");
  const auto r = run_esam(convert_args(rec, root, camera));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("written as 0..2"), std::string::npos) << r.output;

  io::SequenceOptions so;
  so.intrinsics = io::Intrinsics{200, 200, 160, 120};
  so.depth_scale = 0.001;
  const io::Sequence tum = io::open_sequence(rec.string(), so);
  ASSERT_EQ(tum.format, "tum");
  const io::Sequence copy = io::open_sequence(root.string(), {.scene = "tum"});
  ASSERT_EQ(copy.frames.size(), 3u);
  const auto source = pipeline::open_mask_source("auto", tum);
  pipeline::FrameOptions fo;
  fo.num_points = kPoints;
  fo.seed = kSeed;
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(copy.frames[i].name, std::to_string(i));
    const pipeline::PreparedFrame want = pipeline::prepare_sequence_frame(tum, i, *source, fo);
    ASSERT_FALSE(want.skipped) << want.skip_reason;
    expect_same_input(pipeline::prepare_processed_frame(copy, i).input, want.input, "tum frame " + want.name);
  }
}

// A recording without gt/ converts its frames only and says the scene cannot be evaluated.
TEST(ConvertProcessed, RecordingWithoutGroundTruth) {
  const fs::path rec = scene_copy("plain");
  fs::remove_all(rec / "gt");
  const fs::path root = fresh_root("plain_root");
  const auto r = run_esam(convert_args(rec, root, "--scene plain_scene"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("no ground truth"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::is_directory(root / "points" / "plain_scene"));
  EXPECT_FALSE(fs::exists(root / "points" / "plain_scene.bin"));
  EXPECT_FALSE(fs::exists(root / "instance_mask"));
}

TEST(ConvertProcessed, ExistingSceneNeedsForce) {
  const fs::path root = fresh_root("force");
  ASSERT_EQ(run_esam(convert_args(synth_scene(), root)).code, 0);
  expect_failure(run_esam(convert_args(synth_scene(), root)), (root / "points" / "room").string(), "--force");
  // --force replaces the scene: no frame of the earlier conversion is left behind.
  const auto r = run_esam(convert_args(synth_scene(), root, "--max-frames 1 --force"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(io::open_sequence(root.string(), {.scene = "room"}).frames.size(), 1u);
  EXPECT_TRUE(fs::exists(root / "points" / "room.bin"));
}

TEST(ConvertProcessed, BadArgumentsAndInputs) {
  const fs::path root = fresh_root("bad");
  expect_failure(run_esam("convert " + synth_scene().string() + " --to scannet --out " + root.string()), "--to",
                 "unknown target 'scannet'");
  expect_failure(run_esam(convert_args(synth_scene(), root, "--masks sam")), "--masks", "does not run SAM");
  expect_failure(run_esam(convert_args(synth_scene(), root, "--scene 0042")), "--scene", "all digits");
  expect_failure(run_esam(convert_args(work_dir() / "no_such_recording", root)), "no_such_recording", "no such folder");

  // Processed input: a converted split, and a single processed recording.
  const fs::path split = fresh_root("bad_split");
  ASSERT_EQ(run_esam(convert_args(synth_scene(), split, "--max-frames 1")).code, 0);
  expect_failure(run_esam(convert_args(split, root)), split.string(), "already in ESAM's processed layout");
  const fs::path single = fresh_root("bad_single");
  fs::create_directories(single);
  fs::copy(split / "points" / "room", single / "points", fs::copy_options::recursive);
  fs::copy(split / "super_points" / "room", single / "super_points", fs::copy_options::recursive);
  expect_failure(run_esam(convert_args(single, root)), single.string(), "already in ESAM's processed layout");
  expect_failure(run_esam(convert_args(synth_scene(), root, "--format processed")), "--format", "already");

  // A synthetic GT folder missing a file: named, and nothing is written.
  const fs::path rec = scene_copy("no_segments");
  fs::remove(rec / "gt" / "segments.json");
  const fs::path root2 = fresh_root("bad_gt");
  expect_failure(run_esam(convert_args(rec, root2)), (rec / "gt" / "segments.json").string(), "missing");
  EXPECT_FALSE(fs::exists(root2 / "points"));

  // An unreadable image part-way: named, and the frames written before it are removed again.
  const fs::path broken = scene_copy("broken");
  test::write_text_file(broken / "depth" / "2.png", "this is not a PNG");
  const fs::path root3 = fresh_root("bad_image");
  expect_failure(run_esam(convert_args(broken, root3)), "depth/2.png", "cannot read");
  EXPECT_FALSE(fs::exists(root3 / "points" / "broken"));
  EXPECT_FALSE(fs::exists(root3 / "super_points" / "broken"));
}

// The stand-in ids of the synthetic classes: wall 1, floor 3, ceiling void, things onto ScanNet200's
// thing ids in order.
TEST(ConvertProcessed, StandInClassIds) {
  const std::vector<io::StandInClass> classes = io::stand_in_classes((synth_scene() / "gt" / "classes.json").string(),
                                                                     {2, 4, 5, 6, 7, 8, 9, 10, 11, 13, 14, 15, 16});
  std::map<std::string, int64_t> by_name;
  for (const auto& c : classes) by_name[c.name] = c.scannet_id;
  EXPECT_EQ(by_name["wall"], 1);
  EXPECT_EQ(by_name["floor"], 3);
  EXPECT_EQ(by_name["ceiling"], 0);
  EXPECT_EQ(by_name["chair"], 2);            // the first thing class (4) → the first thing id
  EXPECT_EQ(classes.back().scannet_id, 15);  // twelve thing classes
  std::set<int64_t> things;
  for (const auto& c : classes)
    if (c.thing) things.insert(c.scannet_id);
  EXPECT_EQ(things.size(), 12u);
  // More thing classes than ids to stand in for them.
  const std::string err = test::error_of([&] {
    io::stand_in_classes((synth_scene() / "gt" / "classes.json").string(), {2, 4});
  });
  EXPECT_NE(err.find("only 2 ScanNet200 thing ids"), std::string::npos) << err;
}

// Two classes sharing an object number (4003 and 5003 are valid synthetic ids) cannot be told apart in the
// processed layout: refused, naming the file.
TEST(ConvertProcessed, SharedObjectNumberIsRefused) {
  const fs::path gt = test::fresh_dir("convert_shared_number");
  test::write_binary(gt / "points.bin", std::vector<float>{0, 0, 0, 1, 2, 3, 1, 0, 0, 1, 2, 3});
  test::write_binary(gt / "instance_mask.bin", std::vector<int64_t>{4003, 5003});
  test::write_binary(gt / "semantic_mask.bin", std::vector<int64_t>{4, 5});
  test::write_text_file(gt / "classes.json",
                        R"({"names": {"1": "wall", "4": "chair", "5": "table"}, "stuff": [1], "thing": [4, 5]})");
  test::write_text_file(gt / "segments.json", R"({"segIndices": [0, 1]})");
  const std::string err = test::error_of([&] { io::convert_synthetic_gt(gt.string(), {2, 4, 5}); });
  EXPECT_NE(err.find("instance_mask.bin"), std::string::npos) << err;
  EXPECT_NE(err.find("same object number 3"), std::string::npos) << err;
  // With distinct numbers it converts: object ids 3 and 4, stand-in classes 2 and 4.
  test::write_binary(gt / "instance_mask.bin", std::vector<int64_t>{4003, 5004});
  const io::ProcessedSceneGt ok = io::convert_synthetic_gt(gt.string(), {2, 4, 5});
  EXPECT_EQ(ok.instance, (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(ok.semantic, (std::vector<int64_t>{2, 4}));
  EXPECT_EQ(ok.num_objects, 2u);
  fs::remove_all(gt);
}
