// The `esam eval` readers: run directories, synthetic ground truth and the ESAM processed ScanNet
// layout — exact round trips of what the tests write, and for every kind of bad input a clear
// esam::Error that names the offending file. CPU only.
#include <gtest/gtest.h>

#include <algorithm>

#include "esam/error.h"
#include "eval/evaluate_run.h"
#include "eval/gt_loader.h"
#include "eval/report.h"
#include "eval/run_loader.h"
#include "eval/scannet_labels.h"
#include "kernel_expect.h"
#include "test_eval_fixture.h"

namespace esam::eval {
namespace {

using namespace esam::test::eval_fixture;
using esam::test::error_of;

SyntheticGt small_gt() {
  SyntheticGt g;
  g.vertices = line_vertices(300);
  g.instance.assign(300, 0);
  g.semantic.assign(300, 2);
  paint(g, 0, 120, 4001, 4);
  paint(g, 120, 250, 5002, 5);
  for (size_t v = 0; v < 300; ++v) g.segments.push_back(int64_t(v / 10));
  return g;
}

TEST(EvalLoadRun, RandomRoundTrip) {
  SplitMix64 rng{77};
  const size_t np = 257;
  std::vector<Xyz> points;
  for (size_t p = 0; p < np; ++p)
    points.push_back({float(rng.unit()), float(rng.unit()) - 0.5f, float(rng.unit()) * 3.f});
  std::vector<RunInstance> insts;
  for (int j = 0; j < 7; ++j) {
    RunInstance r{1.0 - 0.1 * j, int32_t(rng.below(9)), {}};
    for (uint32_t p = 0; p < np; ++p)
      if (rng.below(3) == 0) r.points.push_back(p);
    insts.push_back(r);
  }
  insts.push_back({0.05, 0, {}});  // an empty instance is allowed
  const fs::path d = fresh_dir("run_roundtrip");
  write_run(d, points, insts);
  const RunResult run = load_run(d.string());
  ASSERT_EQ(run.num_points(), np);
  for (size_t p = 0; p < np; ++p)
    for (int k = 0; k < 3; ++k) ASSERT_EQ(run.points_xyz[3 * p + k], points[p][k]);
  ASSERT_EQ(run.predictions.size(), insts.size());
  for (size_t j = 0; j < insts.size(); ++j) {
    EXPECT_EQ(run.predictions[j].vertices, insts[j].points);
    EXPECT_EQ(run.predictions[j].score, insts[j].score);
    EXPECT_EQ(run.predictions[j].label, insts[j].label);
    EXPECT_EQ(run.instance_ids[j], int64_t(j + 1));
  }
}

TEST(EvalLoadRun, BadInputsNameTheFile) {
  const fs::path d = fresh_dir("run_bad");
  const std::vector<Xyz> pts = line_vertices(10);
  const std::vector<RunInstance> good = {{0.9, 0, {1, 2, 3}}, {0.5, 0, {0, 9}}};
  const std::string json_file = (d / "instances.json").string();
  auto reset = [&] {
    fs::remove_all(d);
    write_run(d, pts, good);
  };
  auto load = [&] { load_run(d.string()); };
  auto edit_json = [&](auto&& change) {
    reset();
    nlohmann::json j = run_json(pts.size(), good);
    change(j);
    write_text(d / "instances.json", j.dump());
  };

  reset();
  EXPECT_NO_THROW(load());
  expect_error_with([&] { load_run((d / "nope").string()); }, {"nope", "not a directory"});
  fs::remove(d / "instances.json");
  expect_error_with(load, {json_file, "cannot open"});
  reset();
  write_text(d / "instances.json", "{\"format\": \"esam-vk-instances\", ");
  expect_error_with(load, {json_file, "not valid JSON"});
  edit_json([](nlohmann::json& j) { j["format"] = "something-else"; });
  expect_error_with(load, {json_file, "format"});
  edit_json([](nlohmann::json& j) { j["version"] = 2; });
  expect_error_with(load, {json_file, "version"});
  edit_json([](nlohmann::json& j) { j["num_points"] = 11; });
  expect_error_with(load, {json_file, "num_points", "points.bin", "10 points"});
  edit_json([](nlohmann::json& j) { j["instances"][1].erase("score"); });
  expect_error_with(load, {json_file, "instance 1", "score"});
  edit_json([](nlohmann::json& j) { j["instances"][0]["score"] = "high"; });
  expect_error_with(load, {json_file, "instance 0", "score", "not a number"});
  edit_json([](nlohmann::json& j) { j["instances"][1]["score"] = 0.95; });
  expect_error_with(load, {json_file, "instance 1", "descending"});
  edit_json([](nlohmann::json& j) { j["instances"][1]["id"] = 1; });
  expect_error_with(load, {json_file, "instance 1", "repeats"});
  edit_json([](nlohmann::json& j) { j["instances"][1]["offset"] = 4; });
  expect_error_with(load, {json_file, "instance 1", "outside", "instance_points.bin"});
  edit_json([](nlohmann::json& j) { j["instances"][0]["aabb"] = {1, 2, 3}; });
  expect_error_with(load, {json_file, "instance 0", "aabb"});
  edit_json(
      [](nlohmann::json& j) { j["instances"][0]["aabb"][2] = nullptr; });  // a non-finite float, as writers emit it
  EXPECT_NO_THROW(load());
  edit_json([](nlohmann::json& j) { j["instances"][0]["aabb"][2] = "x"; });
  expect_error_with(load, {json_file, "instance 0", "aabb"});
  edit_json([](nlohmann::json& j) { j["instances"][0]["label"] = 1.5; });
  expect_error_with(load, {json_file, "instance 0", "label", "not an integer"});
  edit_json([](nlohmann::json& j) { j["instances"][0]["first_frame"] = 7; });
  expect_error_with(load, {json_file, "first_frame"});
  edit_json([](nlohmann::json& j) { j["instances"][1]["num_points"] = 1; });
  expect_error_with(load, {"instance_points.bin", "holds 5 indices", "account for 4"});

  reset();
  write_bin(d / "points.bin", std::vector<float>(6 * 10 + 1, 0.f));
  expect_error_with(load, {(d / "points.bin").string(), "not a multiple of the row size 24"});
  reset();
  write_bin(d / "instance_points.bin", std::vector<uint8_t>{1, 0, 0, 0, 2, 0});
  expect_error_with(load, {(d / "instance_points.bin").string(), "6 bytes", "row size 4"});
  reset();
  fs::remove(d / "instance_points.bin");
  expect_error_with(load, {(d / "instance_points.bin").string(), "cannot open"});
  reset();
  write_bin(d / "instance_points.bin", std::vector<uint32_t>{1, 2, 10, 0, 9});
  expect_error_with(load, {json_file, "instance 0", "point index 10", "out of range"});
  reset();
  write_bin(d / "instance_points.bin", std::vector<uint32_t>{1, 3, 2, 0, 9});
  expect_error_with(load, {json_file, "instance 0", "not strictly ascending"});
  reset();
  std::vector<float> rows = rows6(pts);
  rows[6 * 4 + 1] = std::numeric_limits<float>::quiet_NaN();
  write_bin(d / "points.bin", rows);
  expect_error_with(load, {(d / "points.bin").string(), "point 4", "non-finite"});
}

TEST(EvalLoadGt, SyntheticRandomRoundTripAndDetection) {
  // Random ScanNet-encoded ids over random vertices: the loader must return exactly the ids, the xyz
  // and the segments it was given, from DIR and from DIR/gt alike.
  SplitMix64 rng{5};
  SyntheticGt g;
  const size_t nv = 999;
  for (size_t v = 0; v < nv; ++v) {
    g.vertices.push_back({float(rng.unit() * 4), float(rng.unit() * 4), float(rng.unit() * 3)});
    const uint32_t r = rng.below(5);
    const int64_t cls = r < 2 ? int64_t(r + 1) : r == 2 ? 0 : int64_t(r + 1);  // 1, 2, void 0, 4, 5
    g.semantic.push_back(cls);
    g.instance.push_back(cls >= 4 ? cls * 1000 + 1 + rng.below(7) : 0);
    g.segments.push_back(int64_t(rng.below(100000)));
  }
  const fs::path d = fresh_dir("gt_roundtrip");
  write_synthetic_gt(d, g);
  for (const fs::path& where : {d, d / "gt"}) {
    const GroundTruth gt = load_ground_truth(where.string());
    ASSERT_EQ(gt.num_vertices(), nv);
    for (size_t v = 0; v < nv; ++v) {
      ASSERT_EQ(gt.gt_ids[v], uint32_t(g.instance[v])) << v;
      ASSERT_EQ(gt.segments[v], uint32_t(g.segments[v])) << v;
      for (int k = 0; k < 3; ++k) ASSERT_EQ(gt.vertices_xyz[3 * v + k], g.vertices[v][k]);
    }
    EXPECT_EQ(gt.thing_labels, (std::vector<int32_t>{4, 5}));
    EXPECT_EQ(gt.class_names.at(5), "table");
    EXPECT_EQ(gt.segments_file, (d / "gt" / "segments.json").string());
  }
  // --stuff-ids 5 makes the tables void.
  const GroundTruth no_tables = load_ground_truth(d.string(), GtOptions{"", "scannet200", std::vector<int64_t>{5}});
  EXPECT_EQ(no_tables.thing_labels, (std::vector<int32_t>{4}));
  for (size_t v = 0; v < nv; ++v) ASSERT_EQ(no_tables.gt_ids[v], g.semantic[v] == 5 ? 0u : uint32_t(g.instance[v]));
}

TEST(EvalLoadGt, SyntheticBadInputsNameTheFile) {
  const fs::path d = fresh_dir("gt_bad");
  const fs::path gt = d / "gt";
  auto reset = [&](const SyntheticGt& g) {
    fs::remove_all(d);
    write_synthetic_gt(d, g);
  };
  auto load = [&] { load_ground_truth(d.string()); };
  const SyntheticGt good = small_gt();
  reset(good);
  EXPECT_NO_THROW(load());

  fs::remove(gt / "instance_mask.bin");
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "cannot open"});
  reset(good);
  write_bin(gt / "instance_mask.bin", std::vector<uint8_t>(300 * 8 - 3, 0));
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "not a multiple of the row size 8"});
  reset(good);
  write_bin(gt / "semantic_mask.bin", std::vector<int64_t>(299, 0));
  expect_error_with(load, {(gt / "semantic_mask.bin").string(), "299 values", "points.bin", "300 vertices"});
  reset(good);
  write_bin(gt / "points.bin", std::vector<float>{});
  expect_error_with(load, {(gt / "points.bin").string(), "no vertices"});
  reset(good);
  write_text(gt / "classes.json", "{\"names\": {}, \"stuff\": [1],");
  expect_error_with(load, {(gt / "classes.json").string(), "not valid JSON"});
  reset(good);
  write_text(gt / "classes.json", R"({"names": {}, "stuff": [1, 2, 3]})");
  expect_error_with(load, {(gt / "classes.json").string(), "thing"});
  reset(good);
  write_text(gt / "classes.json", R"({"names": {"x": "chair"}, "stuff": [1], "thing": [4, 5]})");
  expect_error_with(load, {(gt / "classes.json").string(), "\"x\""});
  reset(good);
  write_text(gt / "classes.json", R"({"names": {}, "stuff": [1, 4], "thing": [4, 5]})");
  expect_error_with(load, {(gt / "classes.json").string(), "both stuff and thing"});

  SyntheticGt g = good;
  g.instance[17] = 1001;  // class 1 (wall) is not a thing class
  g.semantic[17] = 1;
  reset(g);
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "vertex 17", "not a thing class"});
  g = good;
  g.instance[18] = 4000;  // instance number 0
  reset(g);
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "vertex 18", "instance number 0"});
  g = good;
  g.instance[19] = 42;  // a "group" id below 1000
  reset(g);
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "vertex 19", "not a thing class"});
  g = good;
  g.semantic[20] = 5;  // disagrees with instance 4001
  reset(g);
  expect_error_with(load, {(gt / "instance_mask.bin").string(), "vertex 20", "semantic_mask.bin", "class 5"});
  g = good;
  g.semantic[21] = -3;
  reset(g);
  expect_error_with(load, {(gt / "semantic_mask.bin").string(), "vertex 21", "negative"});
  g = good;
  g.segments.pop_back();
  reset(g);
  expect_error_with(load, {(gt / "segments.json").string(), "299 segment ids for 300 vertices"});
  g = good;
  g.segments[5] = -1;
  reset(g);
  expect_error_with(load, {(gt / "segments.json").string(), "segIndices[5]", "out of range"});
  reset(good);
  write_text(gt / "segments.json", R"({"segments": []})");
  expect_error_with(load, {(gt / "segments.json").string(), "segIndices"});
  expect_error_with([&] { load_ground_truth(fresh_dir("gt_empty").string()); }, {"gt_empty", "no ground truth found"});
  expect_error_with(
      [&] {
        load_ground_truth(d.string(), GtOptions{"", "scannet200", std::vector<int64_t>{4, 5}});
      },
      {"--stuff-ids", "no thing class"});
}

// An ESAM processed ScanNet root with one scene of 400 vertices; raw ids (ScanNet200):
//   [0,150)   chair (2), object 1          → thing 2001
//   [150,250) floor (3), object 2          → stuff: void
//   [250,350) door (5), object 3           → thing 5003
//   [350,370) raw 12 (not a benchmark id), object 4 → unlabeled: void
//   [370,390) wall (1), object 0           → void
//   [390,400) door (5), object 0 (unannotated) → void
struct ScanNetScene {
  std::vector<int64_t> inst, sem;
};
ScanNetScene scannet_scene() {
  ScanNetScene s;
  auto fill = [&](size_t n, int64_t sem, int64_t inst) {
    s.sem.insert(s.sem.end(), n, sem);
    s.inst.insert(s.inst.end(), n, inst);
  };
  fill(150, 2, 1);
  fill(100, 3, 2);
  fill(100, 5, 3);
  fill(20, 12, 4);
  fill(20, 1, 0);
  fill(10, 5, 0);
  return s;
}
void write_scannet(const fs::path& root, const std::string& scene, const ScanNetScene& s, bool segments = true) {
  write_bin(root / "points" / (scene + ".bin"), rows6(line_vertices(s.inst.size())));
  write_bin(root / "instance_mask" / (scene + ".bin"), s.inst);
  write_bin(root / "semantic_mask" / (scene + ".bin"), s.sem);
  if (segments) {
    std::vector<int64_t> seg;
    for (size_t v = 0; v < s.sem.size(); ++v) seg.push_back(int64_t(v / 25) * 1000);
    write_text(root / "scans" / scene / (scene + "_vh_clean_2.0.010000.segs.json"),
               nlohmann::json{{"segIndices", seg}}.dump());
  }
}

TEST(EvalLoadGt, ScanNetLayout) {
  const fs::path root = fresh_dir("scannet");
  const std::string scene = "scene0011_00";
  write_scannet(root, scene, scannet_scene());
  const GroundTruth gt = load_ground_truth(root.string(), GtOptions{scene});
  ASSERT_EQ(gt.num_vertices(), 400u);
  for (size_t v = 0; v < 400; ++v) {
    const uint32_t want = v < 150 ? 2001 : v >= 250 && v < 350 ? 5003 : 0;
    ASSERT_EQ(gt.gt_ids[v], want) << "vertex " << v;
    ASSERT_EQ(gt.segments[v], uint32_t(v / 25 * 1000));
  }
  EXPECT_EQ(gt.thing_labels.size(), 198u);  // the 200 ScanNet200 ids minus wall and floor
  EXPECT_TRUE(std::count(gt.thing_labels.begin(), gt.thing_labels.end(), 2));
  EXPECT_FALSE(std::count(gt.thing_labels.begin(), gt.thing_labels.end(), 3));
  EXPECT_FALSE(std::count(gt.thing_labels.begin(), gt.thing_labels.end(), 12));

  // --stuff-ids 1: the floor becomes a thing instance.
  const GroundTruth floor_thing =
      load_ground_truth(root.string(), GtOptions{scene, "scannet200", std::vector<int64_t>{1}});
  EXPECT_EQ(floor_thing.gt_ids[200], 3002u);
  EXPECT_EQ(floor_thing.gt_ids[380], 0u);
  // NYU40 ids (ScanNet 20 classes): 2 is the floor there (stuff) and 3 (cabinet) a thing; 5 is a thing, 12 is.
  const GroundTruth nyu = load_ground_truth(root.string(), GtOptions{scene, "scannet20"});
  EXPECT_EQ(nyu.gt_ids[0], 0u);
  EXPECT_EQ(nyu.gt_ids[200], 3002u);
  EXPECT_EQ(nyu.gt_ids[300], 5003u);
  EXPECT_EQ(nyu.gt_ids[360], 12004u);
  EXPECT_EQ(nyu.thing_labels.size(), 18u);

  // Segments are optional in this layout.
  const fs::path bare = fresh_dir("scannet_noseg");
  write_scannet(bare, scene, scannet_scene(), false);
  EXPECT_TRUE(load_ground_truth(bare.string(), GtOptions{scene}).segments.empty());

  // GT as prediction scores 1 (thing instances: 2001 and 5003; the floor and object 4 are void).
  std::vector<Xyz> verts = line_vertices(400);
  write_run(root / "run", verts, {{0.8, 0, iota(0, 150)}, {0.7, 0, iota(150, 250)}, {0.6, 0, iota(250, 350)}});
  const EvalReport r = evaluate_run(load_run((root / "run").string()), gt);
  EXPECT_EQ(r.ap.ap, 1.0);
  EXPECT_EQ(r.ap.ap50, 1.0);
  EXPECT_EQ(r.ap.ap25, 1.0);
  EXPECT_EQ(r.gt_instances, 2u);
  EXPECT_EQ(r.ap.classes[0].counts[0].ignored, 1u);  // the floor prediction lies on void
}

TEST(EvalLoadGt, ScanNetBadInputsNameTheFile) {
  const fs::path root = fresh_dir("scannet_bad");
  const std::string scene = "scene0000_01";
  auto load = [&] { load_ground_truth(root.string(), GtOptions{scene}); };
  write_scannet(root, scene, scannet_scene());
  EXPECT_NO_THROW(load());
  expect_error_with([&] { load_ground_truth(root.string()); }, {root.string(), "--scene"});
  expect_error_with([&] { load_ground_truth(root.string(), GtOptions{"scene9999_00"}); },
                    {(root / "points" / "scene9999_00.bin").string(), "cannot open"});
  expect_error_with([&] { load_ground_truth(root.string(), GtOptions{scene, "nyu"}); }, {"unknown label set", "nyu"});

  ScanNetScene s = scannet_scene();
  s.inst[7] = 1000;
  write_scannet(root, scene, s);
  expect_error_with(load, {(root / "instance_mask" / (scene + ".bin")).string(), "vertex 7", "object id 1000"});
  s = scannet_scene();
  s.inst[8] = -1;
  write_scannet(root, scene, s);
  expect_error_with(load, {(root / "instance_mask" / (scene + ".bin")).string(), "vertex 8"});
  s = scannet_scene();
  s.sem[9] = -2;
  write_scannet(root, scene, s);
  expect_error_with(load, {(root / "semantic_mask" / (scene + ".bin")).string(), "vertex 9", "negative"});
  s = scannet_scene();
  s.sem.pop_back();
  write_scannet(root, scene, s);
  expect_error_with(load, {(root / "semantic_mask" / (scene + ".bin")).string(), "399 values", "400 vertices"});
  write_scannet(root, scene, scannet_scene());
  write_text(root / "scans" / scene / (scene + "_vh_clean_2.0.010000.segs.json"), "[1, 2");
  expect_error_with(load, {"_vh_clean_2.0.010000.segs.json", "not valid JSON"});
}

TEST(EvalLoadGt, NoMappingNeedsPointsEqualToVertices) {
  const fs::path d = fresh_dir("nomap");
  write_synthetic_gt(d / "scene", small_gt());
  write_run(d / "run", line_vertices(299), {{0.9, 0, iota(0, 120)}});
  EvalOptions o;
  o.nearest_neighbour = false;
  expect_error_with([&] { evaluate_run(load_run((d / "run").string()), load_ground_truth((d / "scene").string()), o); },
                    {"--no-mapping", "299 points", "300 vertices"});
}

}  // namespace
}  // namespace esam::eval
