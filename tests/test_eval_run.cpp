// `esam eval` end to end through files: hand-built synthetic scenes and run directories written into a
// temp dir, loaded, mapped (1-NN, segment smoothing) and scored; the expected APs are worked out by hand
// in the comments (PR rule as in test_eval_ap.cpp). CPU only.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "eval/evaluate_run.h"
#include "eval/gt_loader.h"
#include "eval/report.h"
#include "eval/run_loader.h"
#include "test_eval_fixture.h"

namespace esam::eval {
namespace {

using namespace esam::test::eval_fixture;

// 700 vertices on a line: chair 4001 [0,200), table 5002 [200,350), chair 4003 [350,450) (exactly 100
// vertices: counted), table 5004 [450,500) (50: excluded as too small), wall [500,700) (void).
SyntheticGt four_objects_and_a_wall() {
  SyntheticGt g;
  g.vertices = line_vertices(700);
  g.instance.assign(700, 0);
  g.semantic.assign(700, 0);
  paint(g, 0, 200, 4001, 4);
  paint(g, 200, 350, 5002, 5);
  paint(g, 350, 450, 4003, 4);
  paint(g, 450, 500, 5004, 5);
  paint(g, 500, 700, 0, 1);
  g.segments.resize(700);
  std::iota(g.segments.begin(), g.segments.end(), 0);  // one vertex per segment: smoothing is a no-op
  return g;
}

EvalReport evaluate_dirs(const fs::path& run, const fs::path& scene, const EvalOptions& o = {}) {
  return evaluate_run(load_run(run.string()), load_ground_truth(scene.string()), o);
}

void expect_every_threshold(const EvalReport& r, double want) {
  const std::vector<double> per = ap_per_threshold(r.ap);
  for (size_t t = 0; t < per.size(); ++t) EXPECT_NEAR(per[t], want, 1e-12) << "IoU " << r.ap.thresholds[t];
  EXPECT_NEAR(r.ap.ap, want, 1e-12);
  EXPECT_NEAR(r.ap.ap50, want, 1e-12);
  EXPECT_NEAR(r.ap.ap25, want, 1e-12);
}

TEST(EvalRun, GroundTruthAsPredictionIsOneEverywhere) {
  const fs::path root = fresh_dir("gt_as_pred");
  write_synthetic_gt(root / "scene", four_objects_and_a_wall());
  // The run's map points are the vertices themselves; one instance per GT object (the 50-vertex table
  // too: it is dropped as too small, like its GT). Labels are the model's class indices: 0 = the first
  // thing class (4 chair), 1 = the second (5 table).
  write_run(root / "run", line_vertices(700),
            {{0.9, 0, iota(0, 200)}, {0.8, 1, iota(200, 350)}, {0.7, 0, iota(350, 450)}, {0.6, 1, iota(450, 500)}});
  for (bool class_aware : {false, true}) {
    EvalOptions o;
    o.class_aware = class_aware;
    const EvalReport r = evaluate_dirs(root / "run", root / "scene", o);
    expect_every_threshold(r, 1.0);
    EXPECT_EQ(r.gt_instances, 4u);
    EXPECT_EQ(r.gt_instances_small, 1u);
    EXPECT_EQ(r.ap.predictions_kept, 3u);
    EXPECT_EQ(r.ap.predictions_too_small, 1u);
    EXPECT_EQ(r.ap.diagnostics.matched_gt, 3u);
    EXPECT_EQ(r.ap.diagnostics.fragmentation, 1.0);
    EXPECT_EQ(r.ap.diagnostics.merge_errors, 0u);
    EXPECT_TRUE(r.segment_smoothing);
    EXPECT_EQ(r.ap.classes.size(), class_aware ? 2u : 1u);
  }
  // Same masks given through the gt/ folder itself and without mapping: identical numbers.
  EvalOptions o;
  o.nearest_neighbour = false;
  o.segment_smoothing = false;
  const EvalReport r =
      evaluate_run(load_run((root / "run").string()), load_ground_truth((root / "scene" / "gt").string()), o);
  expect_every_threshold(r, 1.0);
}

TEST(EvalRun, HandComputedAp) {
  // Predictions over the vertices (points = vertices), in descending score order:
  //   P1 0.9 [0,180): 180 of chair 4001 → IoU 0.9: matches at 0.50 … 0.85 and 0.25, not at 0.90
  //        (0.9 is not > 0.9000000000000003).
  //   P2 0.8 [500,700): all on the wall (void) → ignored at every threshold.
  //   P3 0.7 [200,350): exactly table 5002 → TP everywhere.
  //   P4 0.6 [100,200): IoU 0.5 with chair 4001 → at 0.25 a duplicate FP (P1 came first) with score
  //        min(0.9, 0.6); at >= 0.50 it matches nothing and has no void share → FP.
  //   Chair 4003 is never matched (hard FN); table 5004 is excluded. GT counted: 3.
  // th 0.50 … 0.85 and 0.25: entries 0.6F 0.7T 0.9T, 1 hard FN:
  //   s=.6: tp 2 fp 1 fn 1 → p 2/3 r 2/3; s=.7: p 1 r 2/3; s=.9: tp 1 fp 0 fn 2 → p 1 r 1/3; (1, 0)
  //   r = [2/3, 2/3, 1/3, 0] → widths [0, 1/6, 1/3, 1/6] → AP = 2/3.
  // th 0.90: entries 0.6F 0.7T 0.9F, 2 hard FN:
  //   s=.6: tp 1 fp 2 fn 2 → p 1/3 r 1/3; s=.7: tp 1 fp 1 → p 1/2 r 1/3; s=.9: tp 0 fp 1 → p 0 r 0; (1, 0)
  //   r = [1/3, 1/3, 0, 0] → widths [0, 1/6, 1/6, 0] → AP = 1/12.
  // AP = (8·2/3 + 1/12)/9 = 65/108; AP50 = AP25 = 2/3.
  // Fragments: P1 and P4 lie > half on chair 4001, P3 on table 5002; matched at 0.5: 4001 and 5002 →
  // fragmentation 3/2. No prediction covers more than half of two GT → no merge errors.
  const fs::path root = fresh_dir("hand_ap");
  write_synthetic_gt(root / "scene", four_objects_and_a_wall());
  write_run(root / "run", line_vertices(700),
            {{0.9, 0, iota(0, 180)}, {0.8, 0, iota(500, 700)}, {0.7, 0, iota(200, 350)}, {0.6, 0, iota(100, 200)}});
  const EvalReport r = evaluate_dirs(root / "run", root / "scene");
  const std::vector<double> per = ap_per_threshold(r.ap);
  for (size_t t = 0; t < 10; ++t)
    EXPECT_NEAR(per[t], t == 8 ? 1.0 / 12.0 : 2.0 / 3.0, 1e-12) << "IoU " << r.ap.thresholds[t];
  EXPECT_NEAR(r.ap.ap, 65.0 / 108.0, 1e-12);
  EXPECT_NEAR(r.ap.ap50, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.ap.ap25, 2.0 / 3.0, 1e-12);
  const ThresholdCounts& c25 = r.ap.classes[0].counts[kThresholdAp25];
  EXPECT_EQ(c25.gt, 3u);
  EXPECT_EQ(c25.tp, 2u);
  EXPECT_EQ(c25.duplicate_fp, 1u);
  EXPECT_EQ(c25.fp, 1u);
  EXPECT_EQ(c25.ignored, 1u);
  EXPECT_EQ(c25.hard_fn, 1u);
  const ThresholdCounts& c90 = r.ap.classes[0].counts[8];
  EXPECT_EQ(c90.tp, 1u);
  EXPECT_EQ(c90.fp, 2u);
  EXPECT_EQ(c90.hard_fn, 2u);
  EXPECT_EQ(r.ap.diagnostics.matched_gt, 2u);
  EXPECT_EQ(r.ap.diagnostics.fragmentation, 1.5);
  EXPECT_EQ(r.ap.diagnostics.merge_errors, 0u);

  // The JSON carries the same numbers.
  const nlohmann::json j = report_json(r);
  EXPECT_NEAR(j["ap"].get<double>(), 65.0 / 108.0, 1e-12);
  EXPECT_NEAR(j["ap_per_threshold"][8].get<double>(), 1.0 / 12.0, 1e-12);
  EXPECT_EQ(j["gt_instances"], 4);
  EXPECT_EQ(j["gt_instances_small"], 1);
  EXPECT_EQ(j["predictions"], 4);
  EXPECT_EQ(j["fragmentation"], 1.5);
  EXPECT_EQ(j["classes"][0]["counts"][9]["duplicate_fp"], 1);
  EXPECT_EQ(j["mode"], "class-agnostic");
  // And the table shows them.
  const std::string table = format_report_table(r);
  EXPECT_NE(table.find("0.6019"), std::string::npos) << table;
  EXPECT_NE(table.find("0.6667"), std::string::npos) << table;
}

TEST(EvalRun, ClassAwareMatchesOnlyWithinAClass) {
  // P1 covers chair 4001 exactly but is labelled table: class-aware it is an FP of "table" and chair
  // 4001 is missed; class-agnostic it is a TP. P2 = table 5002, P3 = chair 4003, P4 has a label that is
  // no thing class and is dropped as a bad label.
  // Class-aware, at every threshold — chair: GT {4001, 4003}, entries 0.7T, 1 hard FN → p 1 r 1/2,
  //   (1, 0) → AP 1/2; table: GT {5002}, entries 0.9F 0.8T → s=.8: p 1/2 r 1; s=.9: tp 0 fp 1 → p 0 r 0;
  //   (1, 0): r = [1, 0, 0] → widths [1/2, 1/2, 0] → AP 1/4. Mean over the classes: 3/8.
  // Class-agnostic: all three kept predictions are TPs on three GT, P4 ([500,700), on the wall) ignored → 1.
  // The labels are written twice: as the model's class indices (the default: 0 = chair, 1 = table, 7 is
  // beyond the 2 thing classes) and as class ids (--label-ids: 4 chair, 5 table, 1 wall is not a thing).
  const fs::path root = fresh_dir("class_aware");
  write_synthetic_gt(root / "scene", four_objects_and_a_wall());
  write_run(root / "run", line_vertices(700),
            {{0.9, 1, iota(0, 200)}, {0.8, 1, iota(200, 350)}, {0.7, 0, iota(350, 450)}, {0.6, 7, iota(500, 700)}});
  write_run(root / "run_ids", line_vertices(700),
            {{0.9, 5, iota(0, 200)}, {0.8, 5, iota(200, 350)}, {0.7, 4, iota(350, 450)}, {0.6, 1, iota(500, 700)}});
  EvalOptions aware;
  aware.class_aware = true;
  EvalOptions aware_ids = aware;
  aware_ids.labels = LabelMode::class_id;
  for (const auto& [run, o] : {std::pair{"run", aware}, std::pair{"run_ids", aware_ids}}) {
    const EvalReport r = evaluate_dirs(root / run, root / "scene", o);
    expect_every_threshold(r, 3.0 / 8.0);
    ASSERT_EQ(r.ap.classes.size(), 2u);
    EXPECT_EQ(r.ap.classes[0].label, 4);
    EXPECT_NEAR(r.ap.classes[0].ap_mean, 0.5, 1e-12);
    EXPECT_NEAR(r.ap.classes[1].ap_mean, 0.25, 1e-12);
    EXPECT_EQ(r.ap.predictions_bad_label, 1u);
    const std::string table = format_report_table(r);
    EXPECT_NE(table.find("4 chair"), std::string::npos) << table;
    EXPECT_NE(table.find("5 table"), std::string::npos) << table;
    const nlohmann::json j = report_json(r);
    EXPECT_EQ(j["classes"][1]["name"], "table");
    EXPECT_NEAR(j["classes"][1]["ap"].get<double>(), 0.25, 1e-12);
    EXPECT_EQ(j["labels"], o.labels == LabelMode::class_id ? "class-id" : "thing-index");
  }
  expect_every_threshold(evaluate_dirs(root / "run", root / "scene"), 1.0);

  // A class-agnostic run (all labels 0) scored class-aware. As class ids, everything is dropped; as class
  // indices, label 0 is the first thing class (chair): P = chair 4001 is a chair TP, chair 4003 a miss
  // → chair AP 1/2; table has GT and no prediction → 0; mean 1/4. A note says what happened either way.
  write_run(root / "run0", line_vertices(700), {{0.9, 0, iota(0, 200)}});
  const EvalReport r0 = evaluate_dirs(root / "run0", root / "scene", aware_ids);
  EXPECT_EQ(r0.ap.predictions_bad_label, 1u);
  EXPECT_EQ(r0.ap.ap, 0.0);
  ASSERT_EQ(r0.notes.size(), 1u);
  EXPECT_NE(r0.notes[0].find("every predicted label is 0"), std::string::npos);
  const EvalReport r0i = evaluate_dirs(root / "run0", root / "scene", aware);
  EXPECT_EQ(r0i.ap.predictions_bad_label, 0u);
  EXPECT_NEAR(r0i.ap.ap, 0.25, 1e-12);
  ASSERT_EQ(r0i.notes.size(), 1u);
  EXPECT_NE(r0i.notes[0].find("first thing class, 4 chair"), std::string::npos) << r0i.notes[0];
}

TEST(EvalRun, NearestNeighbourAndSmoothingAsComputedByHand) {
  // 400 vertices at x = v: chair 4001 [0,200), chair 4002 [200,400); segments of 50 vertices with
  // sparse ids (7·(v/50) + 3). The run's map points sit at x = 2k + 0.5 (k = 0..199), so vertex v's
  // nearest point is k = floor(v/2) (distance 0.5 against 1.5: exact in float).
  //   A 0.9 points [0,112)  → vertices [0,224): 224 vertices, IoU with 4001 200/224 = 0.893
  //   B 0.8 points [112,200) → vertices [224,400): 176 vertices, IoU with 4002 176/200 = 0.88
  // Without smoothing both match at 0.50 … 0.85 and 0.25 (entries 0.9T 0.8T → AP 1) and neither at
  // 0.90 (two FPs, two misses → AP 0): AP = 8/9, AP50 = AP25 = 1.
  // Smoothing: segment [200,250) holds 24 vertices of A (0.48: cleared) and 26 of B (0.52: set), so A
  // becomes exactly 4001 and B exactly 4002 → 1 at every threshold.
  SyntheticGt g;
  g.vertices = line_vertices(400);
  g.instance.assign(400, 0);
  g.semantic.assign(400, 0);
  paint(g, 0, 200, 4001, 4);
  paint(g, 200, 400, 4002, 4);
  for (size_t v = 0; v < 400; ++v) g.segments.push_back(int64_t(7 * (v / 50) + 3));
  const fs::path root = fresh_dir("nn_smoothing");
  write_synthetic_gt(root / "scene", g);
  std::vector<Xyz> points;
  for (int k = 0; k < 200; ++k) points.push_back({2.f * float(k) + 0.5f, 0.f, 0.f});
  write_run(root / "run", points, {{0.9, 0, iota(0, 112)}, {0.8, 0, iota(112, 200)}});

  EvalOptions raw;
  raw.segment_smoothing = false;
  const EvalReport r_raw = evaluate_dirs(root / "run", root / "scene", raw);
  const std::vector<double> per = ap_per_threshold(r_raw.ap);
  for (size_t t = 0; t < 10; ++t) EXPECT_NEAR(per[t], t == 8 ? 0.0 : 1.0, 1e-12) << "IoU " << r_raw.ap.thresholds[t];
  EXPECT_NEAR(r_raw.ap.ap, 8.0 / 9.0, 1e-12);
  EXPECT_FALSE(r_raw.segment_smoothing);

  const EvalReport r = evaluate_dirs(root / "run", root / "scene");
  EXPECT_TRUE(r.segment_smoothing);
  EXPECT_EQ(r.num_segments, 8u);
  expect_every_threshold(r, 1.0);

  // Without segments.json smoothing is skipped with a note (as ESAM does for data without segments).
  fs::remove(root / "scene" / "gt" / "segments.json");
  const EvalReport r_none = evaluate_dirs(root / "run", root / "scene");
  EXPECT_FALSE(r_none.segment_smoothing);
  ASSERT_EQ(r_none.notes.size(), 1u);
  EXPECT_NEAR(r_none.ap.ap, 8.0 / 9.0, 1e-12);
}

TEST(EvalRun, RandomRunOverPermutedVerticesEqualsDirectEvaluation) {
  // A random scene and random predictions over its vertices; the run stores the vertices in a random
  // order (its points) with the masks re-indexed accordingly. The 1-NN transfer must undo the
  // permutation exactly, so the file path gives bit-identical results to evaluate_instances on the
  // original masks.
  SplitMix64 rng{20261213};
  for (int round = 0; round < 4; ++round) {
    const size_t nv = 1500 + rng.below(800);
    SyntheticGt g;
    for (size_t v = 0; v < nv; ++v)  // distinct random positions (a jittered grid)
      g.vertices.push_back(
          {float(v % 40) + float(rng.unit() * 0.4), float(v / 40) + float(rng.unit() * 0.4), float(rng.unit())});
    g.instance.assign(nv, 0);
    g.semantic.assign(nv, 1);
    // Random runs of vertices become instances of class 4 or 5.
    int next_instance = 1;
    for (size_t v = 0; v < nv;) {
      const size_t len = 20 + rng.below(260);
      const bool thing = rng.below(4) != 0;
      const int64_t cls = 4 + rng.below(2);
      for (size_t u = v; u < std::min(nv, v + len); ++u) {
        g.semantic[u] = thing ? cls : 2;
        g.instance[u] = thing ? cls * 1000 + next_instance : 0;
      }
      if (thing) ++next_instance;
      v += len;
    }
    // Predictions: random intervals (overlapping GT boundaries), descending scores.
    std::vector<Prediction> preds;
    const size_t np = 5 + rng.below(20);
    for (size_t j = 0; j < np; ++j) {
      const uint32_t a = rng.below(uint32_t(nv)), len = 30 + rng.below(300);
      Prediction p;
      for (uint32_t v = a; v < std::min<uint32_t>(uint32_t(nv), a + len); ++v) p.vertices.push_back(v);
      p.score = 1.0 - double(j) / double(np) - rng.unit() * 0.01;
      p.label = int32_t(4 + rng.below(2));
      preds.push_back(p);
    }
    std::vector<uint32_t> perm(nv);  // run point k = vertex perm[k]
    std::iota(perm.begin(), perm.end(), 0u);
    for (size_t i = nv - 1; i > 0; --i) std::swap(perm[i], perm[rng.below(uint32_t(i + 1))]);
    std::vector<uint32_t> point_of(nv);
    std::vector<Xyz> points(nv);
    for (uint32_t k = 0; k < nv; ++k) {
      point_of[perm[k]] = k;
      points[k] = g.vertices[perm[k]];
    }
    std::vector<RunInstance> insts;
    for (const Prediction& p : preds) {
      RunInstance ri{p.score, p.label, {}};
      for (uint32_t v : p.vertices) ri.points.push_back(point_of[v]);
      std::sort(ri.points.begin(), ri.points.end());
      insts.push_back(ri);
    }
    const fs::path root = fresh_dir("random_" + std::to_string(round));
    write_synthetic_gt(root / "scene", g);
    write_run(root / "run", points, insts);

    for (bool class_aware : {false, true}) {
      EvalOptions o;
      o.class_aware = class_aware;
      o.labels = LabelMode::class_id;  // the random labels are class ids (4, 5)
      o.segment_smoothing = false;
      const EvalReport got = evaluate_dirs(root / "run", root / "scene", o);
      Scene s;
      for (int64_t id : g.instance) s.gt_ids.push_back(uint32_t(id));
      s.predictions = preds;
      ApOptions ao;
      ao.thing_labels = {4, 5};
      ao.class_agnostic = !class_aware;
      const ApResult want = evaluate_instances({s}, ao);
      ASSERT_EQ(got.ap.classes.size(), want.classes.size());
      for (size_t c = 0; c < want.classes.size(); ++c)
        for (size_t t = 0; t < want.thresholds.size(); ++t) {
          const double a = got.ap.classes[c].ap[t], b = want.classes[c].ap[t];
          EXPECT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << "round " << round << " class " << c << " t " << t;
          EXPECT_EQ(got.ap.classes[c].counts[t].tp, want.classes[c].counts[t].tp);
          EXPECT_EQ(got.ap.classes[c].counts[t].fp, want.classes[c].counts[t].fp);
        }
      EXPECT_EQ(got.ap.diagnostics.fragments, want.diagnostics.fragments);
      EXPECT_EQ(got.ap.diagnostics.merge_errors, want.diagnostics.merge_errors);
      if (!class_aware) EXPECT_GT(want.classes[0].counts[kThresholdAp25].tp, 0u) << "round " << round << ": degenerate";
    }
  }
}

TEST(EvalRun, SameInputSameReport) {
  const fs::path root = fresh_dir("determinism");
  write_synthetic_gt(root / "scene", four_objects_and_a_wall());
  write_run(root / "run", line_vertices(700), {{0.9, 0, iota(0, 180)}, {0.7, 0, iota(200, 350)}});
  EXPECT_EQ(report_json(evaluate_dirs(root / "run", root / "scene")).dump(),
            report_json(evaluate_dirs(root / "run", root / "scene")).dump());
}

}  // namespace
}  // namespace esam::eval

namespace esam::eval {
namespace {

using namespace esam::test::eval_fixture;

TEST(EvalRun, EmptyRunAndThinglessGt) {
  // A run without points or instances scores 0 against a scene with objects.
  const fs::path root = fresh_dir("empty_run");
  SyntheticGt g;
  g.vertices = line_vertices(300);
  g.instance.assign(300, 0);
  g.semantic.assign(300, 1);
  paint(g, 0, 150, 4001, 4);
  write_synthetic_gt(root / "scene", g);
  write_run(root / "run", {}, {});
  const EvalReport r = evaluate_run(load_run((root / "run").string()), load_ground_truth((root / "scene").string()));
  EXPECT_EQ(r.ap.ap, 0.0);
  EXPECT_EQ(r.ap.ap25, 0.0);
  EXPECT_EQ(r.ap.classes[0].counts[0].hard_fn, 1u);
  EXPECT_TRUE(std::isnan(r.ap.diagnostics.fragmentation));
  EXPECT_TRUE(report_json(r)["fragmentation"].is_null());

  // A scene whose objects are all below 100 vertices has no GT to score: AP is undefined (NaN), shown
  // as "-" in the table and null in the JSON.
  SyntheticGt tiny = g;
  std::fill(tiny.instance.begin(), tiny.instance.end(), 0);
  std::fill(tiny.semantic.begin(), tiny.semantic.end(), 1);
  paint(tiny, 0, 60, 4001, 4);
  write_synthetic_gt(root / "tiny", tiny);
  write_run(root / "run2", line_vertices(300), {{0.9, 0, iota(0, 150)}});
  const EvalReport t = evaluate_run(load_run((root / "run2").string()), load_ground_truth((root / "tiny").string()));
  EXPECT_TRUE(std::isnan(t.ap.ap));
  EXPECT_EQ(t.gt_instances_small, 1u);
  EXPECT_TRUE(report_json(t)["ap"].is_null());
  EXPECT_NE(format_report_table(t).find("all                        -"), std::string::npos) << format_report_table(t);
}

}  // namespace
}  // namespace esam::eval
