// The two visiting orders of the ScanNet matching: GT instances (ascending object id over ESAM's processed
// layout, ascending encoded id where the GT comes encoded) and predictions (the model's output order, kept
// in instances.json as "model_order"). Each case is built so that the two orders give different AP25,
// worked out by hand in the comments (PR rule as in test_eval_ap.cpp). CPU only.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>

#include "esam/error.h"
#include "eval/evaluate_run.h"
#include "eval/gt_loader.h"
#include "eval/instance_ap.h"
#include "eval/report.h"
#include "eval/run_loader.h"
#include "kernel_expect.h"
#include "output/run_files.h"
#include "session/geometric_segmenter.h"
#include "session/online_session.h"
#include "test_eval_fixture.h"
#include "test_session_scene.h"

namespace esam::eval {
namespace {

using namespace esam::test::eval_fixture;
using esam::test::error_of;

Prediction pred(uint32_t begin, uint32_t end, double score, int32_t label = 0) {
  Prediction p;
  for (uint32_t v = begin; v < end; ++v) p.vertices.push_back(v);
  p.score = score;
  p.label = label;
  return p;
}

ApOptions agnostic(std::vector<int32_t> things) {
  ApOptions o;
  o.thing_labels = std::move(things);
  return o;
}

// Adds "model_order" to a run's instances.json (the fixture writes the files without it).
void set_model_order(const fs::path& run, const std::vector<uint32_t>& order) {
  std::ifstream in(run / "instances.json");
  nlohmann::json j = nlohmann::json::parse(in);
  for (size_t k = 0; k < order.size(); ++k) j["instances"][k]["model_order"] = order[k];
  write_text(run / "instances.json", j.dump(1));
}

// ---- GT order ------------------------------------------------------------------------------------

// 500 vertices: G_a = [0,200) with encoded id 2005 (class 2, object 5), G_b = [200,400) with 4003
// (class 4, object 3), [400,500) void. P = [100,300) (0.9) overlaps each by 100: IoU 100/300 = 1/3;
// Q = [0,100) (0.8) lies on G_a only: IoU 100/200 = 1/2. Model order P, Q.
// Encoded-id order visits G_a (2005) first: P (first in its list, 1/3 > 0.25) is its match and Q a
// duplicate FP with min(0.9, 0.8) = 0.8; then G_b finds P used → hard miss. Entries 0.8F 0.9T, 1 FN:
//   s=.8: tp 1 fp 1 fn 1 → p 1/2 r 1/2; s=.9: tp 1 fp 0 fn 1 → p 1 r 1/2; (1, 0).
//   r = [1/2, 1/2, 0] → widths [0, 1/4, 1/4] → AP25 = 1/2.
// Object-id order visits G_b (object 3) first: P is its match; then G_a skips the used P and takes Q.
//   Entries 0.8T 0.9T, no miss → precision 1 everywhere → AP25 = 1.
// At 0.5 neither order matches anything (1/3, and 1/2 is not > 1/2): both predictions are FPs, both GT
// misses → AP50 0.
Scene order_case(GtOrder order, int32_t label_p = 0, int32_t label_q = 0) {
  Scene s;
  s.gt_ids.assign(500, 0);
  std::fill(s.gt_ids.begin(), s.gt_ids.begin() + 200, 2005u);
  std::fill(s.gt_ids.begin() + 200, s.gt_ids.begin() + 400, 4003u);
  s.predictions = {pred(100, 300, 0.9, label_p), pred(0, 100, 0.8, label_q)};
  s.gt_order = order;
  return s;
}

TEST(EvalGtOrder, ObjectIdAndEncodedIdOrdersGiveDifferentAp25) {
  const ApResult enc = evaluate_instances({order_case(GtOrder::encoded_id)}, agnostic({2, 4}));
  const ApResult obj = evaluate_instances({order_case(GtOrder::object_id)}, agnostic({2, 4}));
  EXPECT_NEAR(enc.ap25, 0.5, 1e-12);
  EXPECT_NEAR(obj.ap25, 1.0, 1e-12);
  EXPECT_EQ(enc.ap50, 0.0);
  EXPECT_EQ(obj.ap50, 0.0);
  const ThresholdCounts& e25 = enc.classes[0].counts[kThresholdAp25];
  EXPECT_EQ(e25.tp, 1u);
  EXPECT_EQ(e25.duplicate_fp, 1u);
  EXPECT_EQ(e25.hard_fn, 1u);
  const ThresholdCounts& o25 = obj.classes[0].counts[kThresholdAp25];
  EXPECT_EQ(o25.tp, 2u);
  EXPECT_EQ(o25.fp, 0u);
  EXPECT_EQ(o25.hard_fn, 0u);
  // The per-scene counts of the pooled result.
  ASSERT_EQ(obj.scenes.size(), 1u);
  EXPECT_EQ(obj.scenes[0].gt, 2u);
  EXPECT_EQ(obj.scenes[0].predictions_kept, 2u);
  EXPECT_EQ(obj.scenes[0].matched[kThresholdAp25], 2u);
  EXPECT_EQ(obj.scenes[0].matched[kThresholdAp50], 0u);
  EXPECT_EQ(enc.scenes[0].matched[kThresholdAp25], 1u);
}

TEST(EvalGtOrder, ClassAwareDoesNotDependOnIt) {
  // Same scene, P labelled 4 and Q labelled 2: per class there is one GT, so the order across classes
  // cannot matter. Class 2: G_a ← Q (IoU 1/2 > 0.25) TP; class 4: G_b ← P (1/3) TP → AP25 1 per class,
  // mean 1, in both orders. P touches G_a too but G_a is not of its class: its matched_gt holds G_b only.
  ApOptions aware = agnostic({2, 4});
  aware.class_agnostic = false;
  for (GtOrder order : {GtOrder::encoded_id, GtOrder::object_id}) {
    const ApResult r = evaluate_instances({order_case(order, 4, 2)}, aware);
    EXPECT_NEAR(r.ap25, 1.0, 1e-12) << gt_order_name(order);
    EXPECT_EQ(r.classes[0].counts[kThresholdAp25].tp, 1u);
    EXPECT_EQ(r.classes[1].counts[kThresholdAp25].tp, 1u);
  }
}

TEST(EvalGtOrder, EqualObjectNumbersFallBackToEncodedOrder) {
  // Synthetic GT may reuse an instance number across classes (2005 and 4005). Object-id order then
  // keeps the encoded order between them, so it equals the encoded-id case above: AP25 1/2.
  Scene s = order_case(GtOrder::object_id);
  std::replace(s.gt_ids.begin(), s.gt_ids.end(), 4003u, 4005u);
  EXPECT_NEAR(evaluate_instances({s}, agnostic({2, 4})).ap25, 0.5, 1e-12);
  // With 4003 → 4004 and 2005 → 2003 the object order visits 2003 first, as the encoded one does.
  Scene t = order_case(GtOrder::object_id);
  std::replace(t.gt_ids.begin(), t.gt_ids.end(), 2005u, 2003u);
  std::replace(t.gt_ids.begin(), t.gt_ids.end(), 4003u, 4004u);
  EXPECT_NEAR(evaluate_instances({t}, agnostic({2, 4})).ap25, 0.5, 1e-12);
}

// The same geometry in both GT layouts, through the loaders: each layout picks its official order.
//   processed: chair (raw 2) object 5 on [0,200), door (raw 5) object 3 on [200,400), wall (raw 1)
//              object 1 on [400,500) → encoded 2005, 5003; object order visits 5003 first → AP25 1.
//   synthetic: chair 4005 on [0,200), table 5003 on [200,400), wall [400,500) → encoded order visits
//              4005 first → AP25 1/2.
// The run holds P = [100,300) 0.9 and Q = [0,100) 0.8, model order = file order.
TEST(EvalGtOrder, EachLayoutChoosesItsOfficialOrder) {
  const fs::path root = fresh_dir("gt_order_layouts");
  std::vector<int64_t> inst(500), sem(500);
  for (size_t v = 0; v < 500; ++v) {
    inst[v] = v < 200 ? 5 : v < 400 ? 3 : 1;
    sem[v] = v < 200 ? 2 : v < 400 ? 5 : 1;
  }
  const std::string scene = "scene0001_00";
  write_bin(root / "processed" / "points" / (scene + ".bin"), rows6(line_vertices(500)));
  write_bin(root / "processed" / "instance_mask" / (scene + ".bin"), inst);
  write_bin(root / "processed" / "semantic_mask" / (scene + ".bin"), sem);
  SyntheticGt g;
  g.vertices = line_vertices(500);
  g.instance.assign(500, 0);
  g.semantic.assign(500, 1);
  paint(g, 0, 200, 4005, 4);
  paint(g, 200, 400, 5003, 5);
  write_synthetic_gt(root / "synthetic", g);
  write_run(root / "run", line_vertices(500), {{0.9, 0, iota(100, 300)}, {0.8, 0, iota(0, 100)}});
  set_model_order(root / "run", {0, 1});
  const RunResult run = load_run((root / "run").string());

  const GroundTruth processed = load_ground_truth((root / "processed").string(), GtOptions{scene});
  EXPECT_EQ(processed.gt_order, GtOrder::object_id);
  EXPECT_EQ(processed.layout, "processed");
  const GroundTruth synthetic = load_ground_truth((root / "synthetic").string());
  EXPECT_EQ(synthetic.gt_order, GtOrder::encoded_id);
  EXPECT_EQ(synthetic.layout, "synthetic");

  const EvalReport rp = evaluate_run(run, processed);
  EXPECT_NEAR(rp.ap.ap25, 1.0, 1e-12);
  EXPECT_EQ(report_json(rp)["gt_order"], "object-id");
  EXPECT_NE(format_report_table(rp).find("ascending object id"), std::string::npos);
  const EvalReport rs = evaluate_run(run, synthetic);
  EXPECT_NEAR(rs.ap.ap25, 0.5, 1e-12);
  EXPECT_EQ(report_json(rs)["gt_order"], "encoded-id");

  // The override (--gt-order) swaps the results.
  EvalOptions enc, obj;
  enc.gt_order = GtOrder::encoded_id;
  obj.gt_order = GtOrder::object_id;
  EXPECT_NEAR(evaluate_run(run, processed, enc).ap.ap25, 0.5, 1e-12);
  EXPECT_NEAR(evaluate_run(run, synthetic, obj).ap.ap25, 1.0, 1e-12);
}

TEST(EvalGtOrder, ProcessedObjectWithTwoThingClassesIsAnError) {
  // One object id must have one class (ESAM's evaluation asserts it); otherwise "object id order" and
  // the class-agnostic instance would be ambiguous.
  const fs::path root = fresh_dir("gt_order_two_classes");
  std::vector<int64_t> inst(300, 7), sem(300, 2);
  sem[250] = 5;
  write_bin(root / "points" / "s.bin", rows6(line_vertices(300)));
  write_bin(root / "instance_mask" / "s.bin", inst);
  write_bin(root / "semantic_mask" / "s.bin", sem);
  const std::string msg = error_of([&] { load_ground_truth(root.string(), GtOptions{"s"}); });
  for (const char* want : {"instance_mask", "object id 7", "class 2 at vertex 0", "class 5 at vertex 250"})
    EXPECT_NE(msg.find(want), std::string::npos) << msg;
  // A stuff or unlabelled vertex of the object is void and no conflict.
  sem[250] = 1;
  write_bin(root / "semantic_mask" / "s.bin", sem);
  EXPECT_NO_THROW(load_ground_truth(root.string(), GtOptions{"s"}));
}

TEST(EvalGtOrder, OrdersNeverMoveApOrAp50) {
  // Above IoU 0.5 a prediction qualifies for at most one GT, so neither the GT order nor the prediction
  // order can change anything at 0.50 … 0.90: random scenes give bit-identical per-threshold APs there,
  // whatever the orders, while AP25 may differ.
  SplitMix64 rng{99};
  for (int round = 0; round < 6; ++round) {
    const uint32_t nv = 2000;
    Scene s;
    s.gt_ids.assign(nv, 0);
    uint32_t object = 1 + rng.below(5);
    for (uint32_t v = 0; v < nv;) {
      const uint32_t len = 80 + rng.below(250);
      const uint32_t id =
          rng.below(5) == 0 ? 0u : (rng.below(2) ? 3000u : 5000u) + (object += 1 + rng.below(3)) % 997 + 1;
      for (uint32_t u = v; u < std::min(nv, v + len); ++u) s.gt_ids[u] = id;
      v += len;
    }
    for (int j = 0; j < 30; ++j) {
      const uint32_t a = rng.below(nv), len = 60 + rng.below(400);
      s.predictions.push_back(pred(a, std::min(nv, a + len), double(rng.below(20)) / 20.0));
    }
    std::vector<Scene> variants;
    for (GtOrder order : {GtOrder::encoded_id, GtOrder::object_id}) {
      Scene v = s;
      v.gt_order = order;
      variants.push_back(v);
      for (size_t i = v.predictions.size() - 1; i > 0; --i)
        std::swap(v.predictions[i], v.predictions[rng.below(uint32_t(i + 1))]);
      variants.push_back(v);
    }
    const ApResult base = evaluate_instances({variants[0]}, agnostic({3, 5}));
    for (size_t k = 1; k < variants.size(); ++k) {
      const ApResult r = evaluate_instances({variants[k]}, agnostic({3, 5}));
      for (size_t t = 0; t < kNumApThresholds; ++t) {
        EXPECT_EQ(r.classes[0].ap[t], base.classes[0].ap[t]) << "round " << round << " variant " << k << " t " << t;
        EXPECT_EQ(r.classes[0].counts[t].tp, base.classes[0].counts[t].tp);
        EXPECT_EQ(r.classes[0].counts[t].fp, base.classes[0].counts[t].fp);
      }
      EXPECT_EQ(r.ap, base.ap);
      EXPECT_EQ(r.ap50, base.ap50);
    }
    EXPECT_GT(base.classes[0].counts[kThresholdAp50].tp, 0u) << "round " << round << ": degenerate";
  }
}

// ---- prediction order ----------------------------------------------------------------------------

// 400 vertices, G1 = [0,200) 3001, G2 = [200,400) 3002. P = [100,300) (0.6) has IoU 1/3 with each;
// Q = [0,100) (0.9) IoU 1/2 with G1 only. Only G1's list holds both; G1 is visited first.
// Score order (Q, P): G1 takes Q (0.9); P is a duplicate FP there (min 0.6) but stays unused, so G2 takes
//   P (0.6). Entries 0.6F 0.6T 0.9T, no miss:
//   s=.6: tp 2 fp 1 fn 0 → p 2/3 r 1; s=.9: tp 1 fp 0 fn 1 → p 1 r 1/2; (1, 0).
//   r = [1, 1/2, 0] → widths [1/4, 1/2, 1/4] → AP25 = 1/6 + 1/2 + 1/4 = 11/12.
// Model order (P, Q): G1 takes P; Q is a duplicate (G1 keeps max 0.9, FP min 0.6); G2 finds P used → miss.
//   Entries 0.6F 0.9T, 1 miss: s=.6: p 1/2 r 1/2; s=.9: p 1 r 1/2; (1, 0) → widths [0, 1/4, 1/4] → 1/2.
std::vector<uint32_t> two_objects() {
  std::vector<uint32_t> gt(400, 3001);
  std::fill(gt.begin() + 200, gt.end(), 3002u);
  return gt;
}

TEST(EvalPredictionOrder, ModelOrderAndScoreOrderGiveDifferentAp25) {
  const Scene by_score{two_objects(), {pred(0, 100, 0.9), pred(100, 300, 0.6)}};
  const Scene by_model{two_objects(), {pred(100, 300, 0.6), pred(0, 100, 0.9)}};
  const ApResult s = evaluate_instances({by_score}, agnostic({3}));
  const ApResult m = evaluate_instances({by_model}, agnostic({3}));
  EXPECT_NEAR(s.ap25, 11.0 / 12.0, 1e-12);
  EXPECT_NEAR(m.ap25, 0.5, 1e-12);
  EXPECT_EQ(s.classes[0].counts[kThresholdAp25].tp, 2u);
  EXPECT_EQ(m.classes[0].counts[kThresholdAp25].tp, 1u);
  EXPECT_EQ(m.classes[0].counts[kThresholdAp25].hard_fn, 1u);
}

TEST(EvalPredictionOrder, RunFilesAreEvaluatedInModelOrder) {
  // instances.json lists Q (0.9) then P (0.6), descending score; the model returned P first.
  const fs::path root = fresh_dir("pred_order_run");
  SyntheticGt g;
  g.vertices = line_vertices(400);
  g.instance.assign(400, 0);
  g.semantic.assign(400, 4);
  paint(g, 0, 200, 4001, 4);
  paint(g, 200, 400, 4002, 4);
  write_synthetic_gt(root / "scene", g);
  write_run(root / "run", line_vertices(400), {{0.9, 0, iota(0, 100)}, {0.6, 0, iota(100, 300)}});
  // Without model_order (a run written before it existed): file order, i.e. by score → 11/12.
  const RunResult old = load_run((root / "run").string());
  EXPECT_FALSE(old.model_order_given);
  EXPECT_EQ(old.model_order, (std::vector<uint32_t>{0, 1}));
  const EvalReport r_old = evaluate_run(old, load_ground_truth((root / "scene").string()));
  EXPECT_NEAR(r_old.ap.ap25, 11.0 / 12.0, 1e-12);
  EXPECT_EQ(report_json(r_old)["prediction_order"], "file");
  EXPECT_NE(format_report_table(r_old).find("file order (instances.json has no model_order)"), std::string::npos);

  set_model_order(root / "run", {1, 0});
  const RunResult run = load_run((root / "run").string());
  EXPECT_TRUE(run.model_order_given);
  EXPECT_EQ(run.model_order, (std::vector<uint32_t>{1, 0}));
  EXPECT_EQ(run.predictions[0].score, 0.9);  // still in file order
  const std::vector<Prediction> ordered = predictions_in_model_order(run);
  EXPECT_EQ(ordered[0].score, 0.6);
  EXPECT_EQ(ordered[1].score, 0.9);
  const EvalReport r = evaluate_run(run, load_ground_truth((root / "scene").string()));
  EXPECT_NEAR(r.ap.ap25, 0.5, 1e-12);
  EXPECT_EQ(report_json(r)["prediction_order"], "model");
}

TEST(EvalPredictionOrder, BadModelOrderNamesTheFileAndInstance) {
  const fs::path d = fresh_dir("pred_order_bad");
  const std::vector<RunInstance> insts = {{0.9, 0, {1, 2}}, {0.5, 0, {3}}, {0.4, 0, {4}}};
  const std::string json = (d / "instances.json").string();
  auto with = [&](std::vector<nlohmann::json> orders) {
    fs::remove_all(d);
    write_run(d, line_vertices(10), insts);
    std::ifstream in(d / "instances.json");
    nlohmann::json j = nlohmann::json::parse(in);
    for (size_t k = 0; k < orders.size(); ++k)
      if (!orders[k].is_null()) j["instances"][k]["model_order"] = orders[k];
    write_text(d / "instances.json", j.dump());
    return error_of([&] { load_run(d.string()); });
  };
  EXPECT_EQ(with({2, 0, 1}), "");
  for (const auto& [orders, wants] : std::vector<std::pair<std::vector<nlohmann::json>, std::vector<std::string>>>{
           {{0, nullptr, 1}, {json, "instance 1", "has no \"model_order\""}},
           {{nullptr, 0, 1}, {json, "instance 1", "has \"model_order\""}},
           {{0, 3, 1}, {json, "instance 1", "model_order", "out of range"}},
           {{0, 1, 0}, {json, "instance 2", "model_order 0 repeats instance 0"}},
           {{0, -1, 1}, {json, "instance 1", "model_order"}},
           {{0, "x", 1}, {json, "instance 1", "model_order", "not an integer"}}}) {
    const std::string msg = with(orders);
    ASSERT_FALSE(msg.empty()) << wants[1];
    for (const std::string& w : wants) EXPECT_NE(msg.find(w), std::string::npos) << msg;
  }
}

// ---- model_order in the run files -----------------------------------------------------------------

TEST(EvalModelOrder, WrittenToInstancesJsonAndReadBack) {
  output::Scene s;
  s.points = {0, 0, 0, 1, 1, 1, 1, 0, 0, 1, 1, 1, 2, 0, 0, 1, 1, 1};
  output::SceneInstance a, b;
  a.id = 7, a.score = 0.9f, a.points = {0, 1}, a.model_order = 1;
  b.id = 3, b.score = 0.2f, b.points = {2}, b.model_order = 0;
  s.instances = {a, b};
  const output::InstanceFiles f = output::instances_bytes(s);
  const nlohmann::json j = nlohmann::json::parse(f.instances_json);
  EXPECT_EQ(j["instances"][0]["model_order"], 1);
  EXPECT_EQ(j["instances"][1]["model_order"], 0);
  const fs::path d = fresh_dir("output_model_order");
  output::write_points_bin((d / "points.bin").string(), s);
  output::write_instances(d.string(), s);
  const output::Scene back = output::read_run_directory(d.string());
  ASSERT_EQ(back.instances.size(), 2u);
  EXPECT_EQ(back.instances[0].model_order, 1u);
  EXPECT_EQ(back.instances[1].model_order, 0u);
  const RunResult run = load_run(d.string());
  EXPECT_TRUE(run.model_order_given);
  EXPECT_EQ(predictions_in_model_order(run)[0].score, double(0.2f));
  // An older file without the key: each instance gets its position.
  nlohmann::json old = j;
  for (auto& inst : old["instances"]) inst.erase("model_order");
  write_text(d / "instances.json", old.dump(1));
  const output::Scene back_old = output::read_run_directory(d.string());
  EXPECT_EQ(back_old.instances[0].model_order, 0u);
  EXPECT_EQ(back_old.instances[1].model_order, 1u);
}

// The session fills model_order from the merger's returned view: storage order while it holds at most
// view_cap instances (so descending score and model order differ), the view_cap best by score above.
TEST(EvalModelOrder, SessionGivesThePositionInTheMergersView) {
  const test::SyntheticRoom room;
  for (size_t cap : {size_t(100), size_t(3)}) {
    session::SessionOptions o;
    o.merge = merge::MergeRule::geometric;
    o.view_cap = cap;
    session::OnlineSession s(nullptr, o, std::make_unique<session::GeometricSegmenter>());
    for (size_t t = 0; t < 6; ++t) s.push(room.frame(t * 7));
    const std::vector<uint32_t> view = s.merger().view();
    const auto inst = s.instances();
    ASSERT_EQ(inst.size(), view.size());
    ASSERT_GE(inst.size(), 2u);
    std::vector<uint32_t> seen(inst.size(), 0);
    bool differs = false;
    for (size_t k = 0; k < inst.size(); ++k) {
      ASSERT_LT(inst[k].model_order, view.size());
      EXPECT_EQ(view[inst[k].model_order], inst[k].id) << "cap " << cap << " instance " << k;
      ++seen[inst[k].model_order];
      if (inst[k].model_order != k) differs = true;
      if (k > 0) EXPECT_GE(inst[k - 1].score, inst[k].score);  // instances.json stays by descending score
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1u), std::ptrdiff_t(inst.size()));
    if (view.size() < s.merger().instances().size()) {
      EXPECT_FALSE(differs) << "above the cap the view is by score, as instances.json";
    } else {
      EXPECT_TRUE(differs) << "the test scene should register instances out of score order";
    }
  }
}

}  // namespace
}  // namespace esam::eval
