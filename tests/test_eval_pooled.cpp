// `esam eval --scenes`: a split of runs scored against a GT root of many scenes as one pooled evaluation
// (host/eval/evaluate_split), over a folder of synthetic scenes and over ESAM's processed layout, with the
// expected APs worked out by hand (PR rule as in test_eval_ap.cpp); the per-scene counts, the table and
// JSON, the CLI, and every kind of bad input. CPU only.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>

#include "cli_util.h"
#include "esam/error.h"
#include "eval/evaluate_split.h"
#include "eval/report.h"
#include "kernel_expect.h"
#include "test_eval_fixture.h"

namespace esam::eval {
namespace {

using namespace esam::test::eval_fixture;
using esam::test::error_of;

void set_model_order(const fs::path& run, const std::vector<uint32_t>& order) {
  std::ifstream in(run / "instances.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (size_t k = 0; k < order.size(); ++k) j["instances"][k]["model_order"] = order[k];
  write_text(run / "instances.json", j.dump(1));
}

// One chair (class 4) on [begin, end) of an n-vertex line, the rest wall (stuff); one segment per vertex.
SyntheticGt one_chair(size_t n, size_t begin, size_t end) {
  SyntheticGt g;
  g.vertices = line_vertices(n);
  g.instance.assign(n, 0);
  g.semantic.assign(n, 1);
  paint(g, begin, end, 4001, 4);
  g.segments.resize(n);
  for (size_t v = 0; v < n; ++v) g.segments[v] = int64_t(v);
  return g;
}

// Three synthetic scenes, each with one chair, and one run per scene (points = vertices):
//   a: chair [0,200) of 300,  P = the chair (0.9)          → TP at every threshold
//   b: chair [0,1000) of 1000, F = [0,150) (0.95)           → IoU 0.15: an FP, the chair a miss
//   c: chair [0,300) of 300,  R = [0,120) (0.5)             → IoU 0.4: a TP at 0.25 only, else FP + miss
// Pooled, th 0.50 … 0.90: entries 0.5F 0.9T 0.95F, 2 misses:
//   s=.5: tp 1 fp 2 fn 2 → p 1/3 r 1/3; s=.9: tp 1 fp 1 fn 2 → p 1/2 r 1/3; s=.95: tp 0 fp 1 → p 0 r 0; (1, 0)
//   r = [1/3, 1/3, 0, 0] → widths [0, 1/6, 1/6, 0] → AP = 1/12 (so AP = AP50 = 1/12).
// Pooled, th 0.25: entries 0.5T 0.9T 0.95F, 1 miss:
//   s=.5: tp 2 fp 1 fn 1 → p 2/3 r 2/3; s=.9: tp 1 fp 1 fn 2 → p 1/2 r 1/3; s=.95: p 0 r 0; (1, 0)
//   r = [2/3, 1/3, 0, 0] → widths [1/6, 1/3, 1/6, 0] → AP25 = 1/9 + 1/6 = 5/18.
// The mean of per-scene AP50s would be (1 + 0 + 0)/3 = 1/3: pooling is not averaging.
void write_synthetic_split(const fs::path& root) {
  write_synthetic_gt(root / "gt" / "a", one_chair(300, 0, 200));
  write_synthetic_gt(root / "gt" / "b", one_chair(1000, 0, 1000));
  write_synthetic_gt(root / "gt" / "c", one_chair(300, 0, 300));
  write_run(root / "runs" / "a", line_vertices(300), {{0.9, 0, iota(0, 200)}});
  write_run(root / "runs" / "b", line_vertices(1000), {{0.95, 0, iota(0, 150)}});
  write_run(root / "runs" / "c", line_vertices(300), {{0.5, 0, iota(0, 120)}});
}

TEST(EvalPooled, SyntheticSplitIsPooledNotAveraged) {
  const fs::path root = fresh_dir("pooled_synthetic");
  write_synthetic_split(root);
  const SplitReport r = evaluate_split((root / "runs").string(), (root / "gt").string());
  EXPECT_EQ(r.gt_layout, "synthetic");
  EXPECT_EQ(r.gt_order, GtOrder::encoded_id);
  ASSERT_EQ(r.scenes.size(), 3u);
  EXPECT_EQ(r.scenes[0].name, "a");
  EXPECT_EQ(r.scenes[2].name, "c");
  EXPECT_NEAR(r.ap.ap, 1.0 / 12.0, 1e-12);
  EXPECT_NEAR(r.ap.ap50, 1.0 / 12.0, 1e-12);
  EXPECT_NEAR(r.ap.ap25, 5.0 / 18.0, 1e-12);
  EXPECT_EQ(r.scenes_smoothed, 3u);
  EXPECT_EQ(r.gt_instances, 3u);
  EXPECT_EQ(r.predictions, 3u);
  // Per-scene counts: matched at 0.5 / 0.25 = a 1/1, b 0/0, c 0/1.
  const std::vector<std::array<uint64_t, 2>> matched = {{1, 1}, {0, 0}, {0, 1}};
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(r.ap.scenes[i].gt, 1u);
    EXPECT_EQ(r.ap.scenes[i].predictions_kept, 1u);
    EXPECT_EQ(r.ap.scenes[i].matched[kThresholdAp50], matched[i][0]) << r.scenes[i].name;
    EXPECT_EQ(r.ap.scenes[i].matched[kThresholdAp25], matched[i][1]) << r.scenes[i].name;
  }
  const nlohmann::json j = split_report_json(r);
  EXPECT_EQ(j["pooled"], true);
  EXPECT_EQ(j["num_scenes"], 3);
  EXPECT_NEAR(j["ap25"].get<double>(), 5.0 / 18.0, 1e-12);
  EXPECT_EQ(j["scenes"][2]["scene"], "c");
  EXPECT_EQ(j["scenes"][2]["gt_instances"], 1);
  EXPECT_EQ(j["scenes"][2]["predictions"], 1);
  EXPECT_EQ(j["scenes"][2]["matched_50"], 0);
  EXPECT_EQ(j["scenes"][2]["matched_25"], 1);
  EXPECT_EQ(j["classes"][0]["counts"][kThresholdAp25]["tp"], 2);
  EXPECT_EQ(j["gt_order"], "encoded-id");
  const std::string table = format_split_table(r);
  EXPECT_NE(table.find("0.0833"), std::string::npos) << table;
  EXPECT_NE(table.find("0.2778"), std::string::npos) << table;
  EXPECT_NE(table.find("total"), std::string::npos) << table;

  // An explicit list picks those scenes, in the order given; {a, c}: entries 0.5F 0.9T at ≥ 0.5 with one
  // miss (c) → s=.5: p 1/2 r 1/2; s=.9: p 1 r 1/2; (1,0) → widths [0, 1/4, 1/4] → AP50 1/2; at 0.25
  // both TPs → AP25 1.
  SplitOptions two;
  two.scenes = "c,a";
  const SplitReport r2 = evaluate_split((root / "runs").string(), (root / "gt").string(), two);
  ASSERT_EQ(r2.scenes.size(), 2u);
  EXPECT_EQ(r2.scenes[0].name, "c");
  EXPECT_NEAR(r2.ap.ap50, 0.5, 1e-12);
  EXPECT_NEAR(r2.ap.ap25, 1.0, 1e-12);
}

// ESAM's processed layout for a split: ROOT/points/<scene>.bin etc. Scene 1 is the GT-order case of
// test_eval_order.cpp — chair (raw 2) object 5 on [0,200), door (raw 5) object 3 on [200,400), wall on
// [400,500); P = [100,300) 0.9, Q = [0,100) 0.8, model order P, Q. Scene 2: one chair [0,200) of 300 and
// its exact prediction (0.7).
// Object-id order (the layout's): scene 1 gives 0.9T (door ← P) and 0.8T (chair ← Q), scene 2 0.7T → AP25 1.
// Encoded-id order: scene 1 gives 0.9T (chair ← P), 0.8F (Q duplicate) and a miss (door); with 0.7T:
//   s=.7: tp 2 fp 1 fn 1 → p 2/3 r 2/3; s=.8: tp 1 fp 1 fn 2 → p 1/2 r 1/3; s=.9: p 1 r 1/3; (1, 0)
//   r = [2/3, 1/3, 1/3, 0] → widths all 1/6 → AP25 = (2/3 + 1/2 + 1 + 1)/6 = 19/36.
// At 0.50 … 0.90 both orders: scene 1 has two FPs (0.8, 0.9) and two misses, scene 2 a TP (0.7):
//   s=.7: p 1/3 r 1/3; s=.8: p 0 r 0; s=.9: p 0 r 0; (1, 0) → widths [1/6, 1/6, 0, 0] → AP = AP50 = 1/18.
void write_processed_split(const fs::path& root) {
  auto scene = [&](const std::string& name, const std::vector<int64_t>& inst, const std::vector<int64_t>& sem) {
    write_bin(root / "gt" / "points" / (name + ".bin"), rows6(line_vertices(inst.size())));
    write_bin(root / "gt" / "instance_mask" / (name + ".bin"), inst);
    write_bin(root / "gt" / "semantic_mask" / (name + ".bin"), sem);
  };
  std::vector<int64_t> i1(500), s1(500), i2(300, 0), s2(300, 1);
  for (size_t v = 0; v < 500; ++v) {
    i1[v] = v < 200 ? 5 : v < 400 ? 3 : 1;
    s1[v] = v < 200 ? 2 : v < 400 ? 5 : 1;
  }
  for (size_t v = 0; v < 200; ++v) i2[v] = 1, s2[v] = 2;
  scene("scene0001_00", i1, s1);
  scene("scene0002_00", i2, s2);
  write_run(root / "runs" / "scene0001_00", line_vertices(500), {{0.9, 0, iota(100, 300)}, {0.8, 0, iota(0, 100)}});
  set_model_order(root / "runs" / "scene0001_00", {0, 1});
  write_run(root / "runs" / "scene0002_00", line_vertices(300), {{0.7, 0, iota(0, 200)}});
  set_model_order(root / "runs" / "scene0002_00", {0});
}

TEST(EvalPooled, ProcessedSplitUsesObjectIdOrder) {
  const fs::path root = fresh_dir("pooled_processed");
  write_processed_split(root);
  const SplitReport r = evaluate_split((root / "runs").string(), (root / "gt").string());
  EXPECT_EQ(r.gt_layout, "processed");
  EXPECT_EQ(r.label_set, "scannet200");
  EXPECT_EQ(r.gt_order, GtOrder::object_id);
  EXPECT_EQ(r.scenes_model_order, 2u);
  EXPECT_EQ(r.scenes_smoothed, 0u);  // no scans/…segs.json: a note says so
  ASSERT_FALSE(r.notes.empty());
  EXPECT_NE(r.notes[0].find("2 scenes without segments"), std::string::npos) << r.notes[0];
  EXPECT_NEAR(r.ap.ap25, 1.0, 1e-12);
  EXPECT_NEAR(r.ap.ap50, 1.0 / 18.0, 1e-12);
  EXPECT_NEAR(r.ap.ap, 1.0 / 18.0, 1e-12);
  EXPECT_EQ(r.ap.scenes[0].gt, 2u);
  EXPECT_EQ(r.ap.scenes[0].matched[kThresholdAp25], 2u);
  EXPECT_EQ(r.gt_instances, 3u);  // the wall (stuff) is void

  SplitOptions enc;
  enc.eval.gt_order = GtOrder::encoded_id;
  const SplitReport re = evaluate_split((root / "runs").string(), (root / "gt").string(), enc);
  EXPECT_NEAR(re.ap.ap25, 19.0 / 36.0, 1e-12);
  EXPECT_EQ(re.ap.scenes[0].matched[kThresholdAp25], 1u);
  EXPECT_EQ(split_report_json(re)["gt_order"], "encoded-id");
}

TEST(EvalPooled, ClassAwarePoolsPerClass) {
  // The synthetic split scored class-aware: every chair is class 4 = thing index 0 (all labels 0).
  // Class 4 has all the GT and predictions → the class-agnostic numbers; class 5 has neither → NaN,
  // left out of the mean. The note about all-zero labels is reported once for the split.
  const fs::path root = fresh_dir("pooled_class_aware");
  write_synthetic_split(root);
  SplitOptions o;
  o.eval.class_aware = true;
  const SplitReport r = evaluate_split((root / "runs").string(), (root / "gt").string(), o);
  ASSERT_EQ(r.ap.classes.size(), 2u);
  EXPECT_NEAR(r.ap.classes[0].ap[kThresholdAp25], 5.0 / 18.0, 1e-12);
  EXPECT_TRUE(std::isnan(r.ap.classes[1].ap[kThresholdAp25]));
  EXPECT_NEAR(r.ap.ap25, 5.0 / 18.0, 1e-12);
  EXPECT_EQ(
      std::count_if(r.notes.begin(), r.notes.end(),
                    [](const std::string& n) { return n.find("every predicted label is 0") != std::string::npos; }),
      1);
  EXPECT_NE(format_split_table(r).find("4 chair"), std::string::npos);
}

TEST(EvalPooled, BadInputsNameTheSceneAndFolder) {
  const fs::path root = fresh_dir("pooled_bad");
  write_synthetic_split(root);
  const std::string runs = (root / "runs").string(), gt = (root / "gt").string();
  auto split = [&](const std::string& scenes, EvalOptions e = {}) {
    SplitOptions o;
    o.scenes = scenes;
    o.eval = e;
    return [=] { evaluate_split(runs, gt, o); };
  };
  // A scene of the list missing from RUNS; an unknown scene; empty and repeated names.
  fs::rename(root / "runs" / "b", root / "runs_b");
  expect_error_with(split("a,b"), {"scene b has no run", (root / "runs" / "b").string()});
  expect_error_with(split("all"), {"no run folder", runs, "b"});
  fs::rename(root / "runs_b", root / "runs" / "b");
  expect_error_with(split("a,zz"), {"unknown scene zz", gt, "3 scenes"});
  expect_error_with(split("a,,c"), {"empty scene name"});
  expect_error_with(split("a,c,a"), {"scene a is listed twice"});
  // A run folder for a scene the GT does not have: an error with all, ignored with a list.
  write_run(root / "runs" / "extra", line_vertices(10), {});
  expect_error_with(split("all"), {"extra", runs, "does not have", "list the scenes"});
  EXPECT_EQ(error_of(split("a,b,c")), "");
  fs::remove_all(root / "runs" / "extra");
  EXPECT_EQ(error_of(split("all")), "");
  // --no-mapping with point and vertex counts that differ: the scene and both counts.
  write_run(root / "runs" / "c", line_vertices(299), {{0.5, 0, iota(0, 120)}});
  EvalOptions no_map;
  no_map.nearest_neighbour = false;
  expect_error_with(split("a,c", no_map), {"scene c:", "299 points", "300 vertices"});
  write_run(root / "runs" / "c", line_vertices(300), {{0.5, 0, iota(0, 120)}});
  // GT files of one scene whose vertex counts disagree: the scene, the file and both counts.
  write_bin(root / "gt" / "b" / "gt" / "semantic_mask.bin", std::vector<int64_t>(999, 1));
  expect_error_with(split("all"), {"scene b:", "semantic_mask.bin", "999 values", "1000 vertices"});
  write_synthetic_gt(root / "gt" / "b", one_chair(1000, 0, 1000));
  // A broken run of one scene: its name and the file.
  write_text(root / "runs" / "a" / "instances.json", "{");
  expect_error_with(split("all"), {"scene a:", "instances.json", "not valid JSON"});
  write_run(root / "runs" / "a", line_vertices(300), {{0.9, 0, iota(0, 200)}});
  // Scenes with different class lists cannot be pooled.
  SyntheticGt other = one_chair(300, 0, 300);
  other.classes_json = R"({"names": {"1": "wall", "4": "chair"}, "stuff": [1], "thing": [4]})";
  write_synthetic_gt(root / "gt" / "c", other);
  expect_error_with(split("all"), {"scene c:", "thing classes", "scene a"});
  write_synthetic_gt(root / "gt" / "c", one_chair(300, 0, 300));
  EXPECT_EQ(error_of(split("all")), "");

  // Roots that are not splits.
  expect_error_with([&] { evaluate_split(runs, (root / "gt" / "a").string()); },
                    {"one synthetic scene", "without --scenes"});
  expect_error_with([&] { evaluate_split((root / "runs" / "a").string(), gt); },
                    {"one run directory", "RUNS/<scene>/"});
  const fs::path mv = fresh_dir("pooled_bad_mv");
  write_bin(mv / "points" / "scene0000_00" / "0.bin", std::vector<float>(6, 0.f));
  write_bin(mv / "instance_mask" / "scene0000_00" / "0.bin", std::vector<int64_t>(1, 0));
  expect_error_with([&] { evaluate_split(runs, mv.string()); }, {"per-frame folders", "points/<scene>.bin"});
  expect_error_with([&] { evaluate_split(runs, fresh_dir("pooled_bad_empty").string()); }, {"no scenes found"});
}

// The command line: `esam eval --pred RUNS --gt ROOT --scenes …` prints the per-scene table and the pooled
// numbers and writes the JSON; the one-scene form is untouched; --scene and --scenes exclude each other.
TEST(EvalPooled, CommandLine) {
  const fs::path root = fresh_dir("pooled_cli");
  write_processed_split(root);
  const std::string runs = (root / "runs").string(), gt = (root / "gt").string(), json = (root / "out.json").string();
  auto r = esam::test::run_esam("eval --pred " + runs + " --gt " + gt + " --scenes all --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* want : {"2 scenes of", "ESAM processed layout", "scene0001_00", "scene0002_00", "total", "match25",
                           "ascending object id", "1.0000", "esam eval: scene 2 of 2"})
    EXPECT_NE(r.output.find(want), std::string::npos) << want << "\n" << r.output;
  std::ifstream f(json);
  const nlohmann::json j = nlohmann::json::parse(f);
  EXPECT_NEAR(j["ap25"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(j["scenes"].size(), 2u);
  EXPECT_EQ(j["scenes"][0]["matched_25"], 2);
  EXPECT_EQ(j["scenes"][0]["gt_instances"], 2);
  EXPECT_EQ(j["scenes"][1]["predictions"], 1);

  r = esam::test::run_esam("eval --pred " + runs + " --gt " + gt +
                           " --scenes scene0001_00,scene0002_00 --gt-order encoded-id --json " + json);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream f2(json);
  EXPECT_NEAR(nlohmann::json::parse(f2)["ap25"].get<double>(), 19.0 / 36.0, 1e-12);

  // The one-scene form, as before.
  r = esam::test::run_esam("eval --pred " + runs + "/scene0001_00 --gt " + gt + " --scene scene0001_00");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("scene scene0001_00"), std::string::npos) << r.output;

  r = esam::test::run_esam("eval --pred " + runs + " --gt " + gt + " --scene scene0001_00 --scenes all");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("excludes"), std::string::npos) << r.output;
  r = esam::test::run_esam("eval --pred " + runs + " --gt " + gt + " --scenes scene0001_00,nope");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("unknown scene nope"), std::string::npos) << r.output;
  r = esam::test::run_esam("eval --pred " + runs + " --gt " + gt + " --scenes all --label-ids");
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("--label-ids applies to --class-aware"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace esam::eval
