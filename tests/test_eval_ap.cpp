// ScanNet instance AP (host/eval/instance_ap) and the mesh mapping (host/eval/mapping) on hand-built
// scenes whose AP is worked out by hand in the comments. CPU only: no Vulkan context is touched.
//
// Worked-example shorthand: the PR points come from the entries sorted by score; at each distinct
// score s: tp = TPs with score >= s, fp = entries with score >= s minus tp, fn = TPs below s + hard
// misses; then the artificial point (p=1, r=0) and AP = Σ pᵢ·(rᵢ₋₁ − rᵢ₊₁)/2 with r₋₁ = r₀, r_end = 0.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <random>
#include <vector>

#include "esam/error.h"
#include "eval/instance_ap.h"
#include "eval/mapping.h"

namespace esam::eval {
namespace {

// Vertices [begin, end) as a list.
std::vector<uint32_t> range(uint32_t begin, uint32_t end) {
  std::vector<uint32_t> v(end - begin);
  std::iota(v.begin(), v.end(), begin);
  return v;
}
std::vector<uint32_t> cat(std::vector<uint32_t> a, const std::vector<uint32_t>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}
Prediction pred(std::vector<uint32_t> verts, double score, int32_t label = 0) {
  Prediction p;
  p.vertices = std::move(verts);
  p.score = score;
  p.label = label;
  return p;
}
// gt[begin, end) = id
void paint(std::vector<uint32_t>& gt, uint32_t begin, uint32_t end, uint32_t id) {
  std::fill(gt.begin() + begin, gt.begin() + end, id);
}
ApOptions agnostic(std::vector<int32_t> things = {3}) {
  ApOptions o;
  o.thing_labels = std::move(things);
  return o;
}
void expect_all_thresholds(const ApResult& r, double want, const char* what) {
  ASSERT_EQ(r.classes.size(), 1u);
  for (size_t t = 0; t < r.thresholds.size(); ++t)
    EXPECT_NEAR(r.classes[0].ap[t], want, 1e-12) << what << " at IoU " << r.thresholds[t];
}

TEST(EvalThresholds, MatchNumpyArange) {
  // np.append(np.arange(0.5, 0.95, 0.05), 0.25): 9 values (0.95 excluded) then 0.25. numpy fills
  // start + i·((start+step) − start), so the third value is 0.6000000000000001, not 0.6.
  std::vector<double> t = iou_thresholds();
  ASSERT_EQ(t.size(), 10u);
  EXPECT_EQ(t[0], 0.5);
  EXPECT_EQ(t[1], 0.55);
  EXPECT_EQ(t[2], 0.6000000000000001);
  EXPECT_EQ(t[8], 0.9000000000000003);
  EXPECT_EQ(t[9], 0.25);
  EXPECT_EQ(t[kThresholdAp50], 0.5);
  EXPECT_EQ(t[kThresholdAp25], 0.25);
}

TEST(EvalPrIntegration, CentralDifferenceOnRawCurve) {
  // Entries (0.9 T), (0.8 F), (0.7 T), no misses:
  //   s=0.7: tp 2, fp 1, fn 0 → p 2/3, r 1;  s=0.8: tp 1, fp 1, fn 1 → p 1/2, r 1/2;
  //   s=0.9: tp 1, fp 0, fn 1 → p 1, r 1/2;  artificial p 1, r 0.
  //   r = [1, .5, .5, 0] → widths [(1−.5)/2, (1−.5)/2, (.5−0)/2, (.5−0)/2] = all 1/4
  //   AP = (2/3 + 1/2 + 1 + 1)/4 = 19/24.
  EXPECT_NEAR(integrate_precision_recall({{0.9, true}, {0.8, false}, {0.7, true}}, 0), 19.0 / 24.0, 1e-15);
  // Nothing detected at all: 0.
  EXPECT_EQ(integrate_precision_recall({}, 3), 0.0);
  // One TP and one miss: p 1, r 1/2 then (1, 0): widths [(.5−0)/2, (.5−0)/2] → AP 1/2.
  EXPECT_NEAR(integrate_precision_recall({{0.4, true}}, 1), 0.5, 1e-15);
}

TEST(EvalAp, PerfectPredictionIsOneEverywhere) {
  // Two objects (200 vertices each) and 100 void vertices; predictions = GT. Entries (0.9 T), (0.8 T):
  // s=0.8: p 1, r 1; s=0.9: p 1, r 1/2; (1, 0). r = [1, .5, 0] → widths [.25, .5, .25] → AP 1.
  std::vector<uint32_t> gt(500, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 400, 3002);
  Scene s{gt, {pred(range(0, 200), 0.9), pred(range(200, 400), 0.8)}};
  ApResult r = evaluate_instances({s}, agnostic());
  expect_all_thresholds(r, 1.0, "perfect");
  EXPECT_DOUBLE_EQ(r.ap, 1.0);
  EXPECT_DOUBLE_EQ(r.ap50, 1.0);
  EXPECT_DOUBLE_EQ(r.ap25, 1.0);
  EXPECT_EQ(r.classes[0].counts[0].tp, 2u);
  EXPECT_EQ(r.classes[0].counts[0].fp, 0u);
  EXPECT_EQ(r.diagnostics.matched_gt, 2u);
  EXPECT_DOUBLE_EQ(r.diagnostics.fragmentation, 1.0);
  EXPECT_EQ(r.diagnostics.merge_errors, 0u);
}

TEST(EvalAp, GtAsPredictionWithShuffledScoresAndBitsets) {
  // Eight objects of 100..170 vertices over two scenes, predictions = GT with random scores, half
  // of them given as bitsets: every entry is a TP, so precision is 1 on the whole curve → AP 1.
  std::mt19937 rng(7);
  std::vector<Scene> scenes;
  for (int sc = 0; sc < 2; ++sc) {
    std::vector<uint32_t> gt(1000, 0);
    Scene s;
    uint32_t at = 0;
    for (uint32_t k = 0; k < 4; ++k) {
      const uint32_t n = 100 + 10 * (4 * sc + k);
      paint(gt, at, at + n, 3000 + k + 1);
      Prediction p = pred(range(at, at + n), std::uniform_real_distribution<double>(0, 1)(rng));
      if (k % 2) {
        p.bitset.assign(1000, false);
        for (uint32_t v : p.vertices) p.bitset[v] = true;
        p.vertices.clear();
      }
      s.predictions.push_back(p);
      at += n + 20;
    }
    s.gt_ids = gt;
    std::shuffle(s.predictions.begin(), s.predictions.end(), rng);
    scenes.push_back(s);
  }
  ApResult r = evaluate_instances(scenes, agnostic());
  expect_all_thresholds(r, 1.0, "gt as prediction");
  EXPECT_EQ(r.classes[0].counts[0].gt, 8u);
}

TEST(EvalAp, DuplicateIsFalsePositive) {
  // GT A [0,200), B [200,400). P1 = A (0.9), P1' = A again (0.8), P2 = B (0.7). A's first qualifying
  // prediction (input order) P1 is the TP; P1' also qualifies → FP carrying min(0.9, 0.8) = 0.8.
  // Entries (0.9 T), (0.8 F), (0.7 T) → AP 19/24 at every threshold (see EvalPrIntegration).
  std::vector<uint32_t> gt(400, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 400, 3002);
  Scene s{gt, {pred(range(0, 200), 0.9), pred(range(0, 200), 0.8), pred(range(200, 400), 0.7)}};
  ApResult r = evaluate_instances({s}, agnostic());
  expect_all_thresholds(r, 19.0 / 24.0, "duplicate");
  EXPECT_EQ(r.classes[0].counts[0].tp, 2u);
  EXPECT_EQ(r.classes[0].counts[0].fp, 1u);
  EXPECT_EQ(r.classes[0].counts[0].duplicate_fp, 1u);
  // Same AP when the duplicate comes first with the higher score: the GT keeps the max, the FP
  // gets the lower one, whatever the order.
  Scene s2{gt, {pred(range(0, 200), 0.8), pred(range(0, 200), 0.9), pred(range(200, 400), 0.7)}};
  expect_all_thresholds(evaluate_instances({s2}, agnostic()), 19.0 / 24.0, "duplicate, reversed");
  // Fragments: A has two predictions lying wholly on it, B one → (2 + 1) / 2 matched GT.
  EXPECT_DOUBLE_EQ(r.diagnostics.fragmentation, 1.5);
}

TEST(EvalAp, PredictionOnVoidIsIgnored) {
  // GT A = [0,200) (3001); void: [200,400) unannotated (0), [400,600) wall (label 1, not a thing).
  // P1 = A (0.9). V = [250,450), wholly void (0.95): unmatched, ignored share 1 > every th → ignored.
  // AP 1 everywhere despite V's higher score.
  std::vector<uint32_t> gt(600, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 400, 600, 1005);
  Scene s{gt, {pred(range(0, 200), 0.9), pred(range(250, 450), 0.95)}};
  ApResult r = evaluate_instances({s}, agnostic());
  expect_all_thresholds(r, 1.0, "void prediction");
  EXPECT_EQ(r.classes[0].counts[0].ignored, 1u);
  EXPECT_EQ(r.classes[0].counts[0].fp, 0u);
}

TEST(EvalAp, PartlyVoidPredictionIgnoredOnlyBelowItsVoidShare) {
  // GT A = [0,200); W = 80 vertices of A + 120 void (0.95), P1 = A (0.9).
  // W: IoU with A = 80/(200+200−80) = 0.25 (no match at 0.25 either: strict >); void share 120/200 = 0.6.
  //   th 0.50, 0.55, 0.25: 0.6 > th → ignored → AP 1.
  //   th 0.60..0.90: 0.6 <= th → FP. Entries (0.9 T), (0.95 F): s=0.9: p 1/2, r 1; s=0.95: p 0, r 0;
  //   (1, 0). r = [1, 0, 0] → widths [.5, .5, 0] → AP = .5·.5 = 0.25.
  // AP = (2·1 + 7·0.25)/9 = 3.75/9, AP50 = 1, AP25 = 1.
  std::vector<uint32_t> gt(400, 0);
  paint(gt, 0, 200, 3001);
  Scene s{gt, {pred(range(0, 200), 0.9), pred(cat(range(120, 200), range(200, 320)), 0.95)}};
  ApResult r = evaluate_instances({s}, agnostic());
  const std::vector<double> want = {1, 1, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 0.25, 1};
  for (size_t t = 0; t < want.size(); ++t) EXPECT_NEAR(r.classes[0].ap[t], want[t], 1e-12) << r.thresholds[t];
  EXPECT_NEAR(r.ap, 3.75 / 9.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.ap50, 1.0);
  EXPECT_DOUBLE_EQ(r.ap25, 1.0);
}

TEST(EvalAp, SmallGtIsExcludedAndItsOverlapIgnored) {
  // GT A = [0,200) (3001), S = [200,299) (3002, 99 vertices < 100 → not GT, not a miss).
  // P1 = A (0.9). PS = S + one void vertex (100 vertices, 0.95): IoU with S = 99/100 > th, so it
  // "matches" S and is neither TP nor FP. PT = S alone (99 vertices) is dropped before matching.
  // Only (0.9 T) remains → AP 1 everywhere, one GT.
  std::vector<uint32_t> gt(400, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 299, 3002);
  Scene s{gt, {pred(range(0, 200), 0.9), pred(range(200, 300), 0.95), pred(range(200, 299), 0.97)}};
  ApResult r = evaluate_instances({s}, agnostic());
  expect_all_thresholds(r, 1.0, "small gt");
  EXPECT_EQ(r.classes[0].counts[0].gt, 1u);
  EXPECT_EQ(r.classes[0].counts[0].hard_fn, 0u);
  EXPECT_EQ(r.predictions_too_small, 1u);
  EXPECT_EQ(r.predictions_kept, 2u);

  // PV = 50 vertices on A + 50 on S (0.96): IoU with A = 50/(200+100−50) = 0.2, with S = 50/149 = 0.336;
  // ignorable share = (0 void + 50 on the small S)/100 = 0.5.
  //   th 0.25: 0.336 > 0.25 → it "matches" S → neither TP nor FP → AP 1.
  //   th 0.50: no match, 0.5 <= 0.5 → FP: entries (0.9 T), (0.96 F) → AP 0.25 (as in PartlyVoid…).
  s.predictions.push_back(pred(cat(range(150, 200), range(200, 250)), 0.96));
  ApResult r2 = evaluate_instances({s}, agnostic());
  EXPECT_NEAR(r2.classes[0].ap[kThresholdAp50], 0.25, 1e-12);
  EXPECT_NEAR(r2.classes[0].ap[kThresholdAp25], 1.0, 1e-12);

  // min_region_size 1: S is a GT and PT (99 vertices) is kept. A: P1 TP (0.9). S, its predictions
  // in input order: PS (IoU 0.99) TP 0.95; PT (IoU 1) duplicate → FP min(0.95, 0.97) = 0.95, S keeps
  // 0.97; PV (IoU 0.336) only at th 0.25: another duplicate → FP min(0.97, 0.96) = 0.96. At th >= 0.5
  // PV matches nothing and nothing of it is ignorable any more → FP 0.96. So at every threshold the
  // entries are (0.9 T), (0.95 F), (0.96 F), (0.97 T):
  //   s=.90: tp 2, fp 2, fn 0 → p 1/2, r 1;   s=.95: tp 1, fp 2, fn 1 → p 1/3, r 1/2;
  //   s=.96: tp 1, fp 1 → p 1/2, r 1/2;       s=.97: tp 1, fp 0 → p 1, r 1/2;   (1, 0).
  //   r = [1, .5, .5, .5, 0] → widths [.25, .25, 0, .25, .25]
  //   AP = .5·.25 + (1/3)·.25 + 0 + .25 + .25 = 17/24.
  ApOptions o = agnostic();
  o.min_region_size = 1;
  ApResult r3 = evaluate_instances({s}, o);
  EXPECT_EQ(r3.classes[0].counts[0].gt, 2u);
  expect_all_thresholds(r3, 17.0 / 24.0, "min_region_size 1");
  EXPECT_EQ(r3.classes[0].counts[kThresholdAp25].duplicate_fp, 2u);
  EXPECT_EQ(r3.predictions_too_small, 0u);
}

TEST(EvalAp, ScoreTies) {
  // GT A = [0,200), B = [200,1200) (1000 vertices). P1 = A, F = [200,350) inside B: IoU 150/1000 <
  // every th → B is a hard miss and F an FP.
  //   tie (both 0.5): one distinct score: tp 1, fp 1, fn 1 → p .5, r .5; (1, 0).
  //     r = [.5, 0] → widths [.25, .25] → AP = .5·.25 + 1·.25 = 0.375, in either input order.
  //   F 0.4: s=.4: p .5, r .5; s=.5: p 1, r .5; (1,0) → widths [0, .25, .25] → AP 0.5.
  //   F 0.6: s=.5: p .5, r .5; s=.6: p 0, r 0; (1,0) → widths [.25, .25, 0] → AP 0.125.
  std::vector<uint32_t> gt(1200, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 1200, 3002);
  auto ap_with = [&](double f_score, bool f_first) {
    Scene s{gt, {pred(range(0, 200), 0.5)}};
    Prediction f = pred(range(200, 350), f_score);
    s.predictions.insert(f_first ? s.predictions.begin() : s.predictions.end(), f);
    return evaluate_instances({s}, agnostic());
  };
  expect_all_thresholds(ap_with(0.5, false), 0.375, "tie");
  expect_all_thresholds(ap_with(0.5, true), 0.375, "tie, FP first");
  expect_all_thresholds(ap_with(0.4, false), 0.5, "FP below");
  expect_all_thresholds(ap_with(0.6, false), 0.125, "FP above");
}

TEST(EvalAp, IouExactlyAtThresholdDoesNotMatch) {
  // GT A = [0,200); P = [0,100): IoU = 100/200 = 0.5 exactly.
  //   th 0.5 (and above): no match → A a miss, P an FP (nothing ignorable): entry (F), 1 miss:
  //     p 0, r 0; (1, 0) → widths [0, 0] → AP 0.
  //   th 0.25: 0.5 > 0.25 → TP, p 1, r 1; (1, 0) → AP 1.
  std::vector<uint32_t> gt(400, 0);
  paint(gt, 0, 200, 3001);
  ApResult r = evaluate_instances({Scene{gt, {pred(range(0, 100), 0.9)}}}, agnostic());
  for (size_t t = 0; t < kNumApThresholds; ++t) EXPECT_EQ(r.classes[0].ap[t], 0.0) << r.thresholds[t];
  EXPECT_EQ(r.ap25, 1.0);
  EXPECT_EQ(r.ap, 0.0);
  EXPECT_EQ(r.classes[0].counts[0].fp, 1u);
  EXPECT_EQ(r.classes[0].counts[0].hard_fn, 1u);
  // One more vertex: IoU 101/200 > 0.5 → AP50 1.
  EXPECT_EQ(evaluate_instances({Scene{gt, {pred(range(0, 101), 0.9)}}}, agnostic()).ap50, 1.0);
  // GT B = [0,400), P = [0,100): IoU = 100/400 = 0.25 exactly → no match at 0.25 either.
  std::vector<uint32_t> gt2(400, 3001);
  EXPECT_EQ(evaluate_instances({Scene{gt2, {pred(range(0, 100), 0.9)}}}, agnostic()).ap25, 0.0);
}

TEST(EvalAp, ClassAwareVersusAgnostic) {
  // Things {3, 5, 7}. GT A = [0,200) label 3 (3001), B = [200,400) label 5 (5002); no label 7 GT.
  // PA = A labelled 3 (0.9), PB = B but labelled 3 (0.95), PX labelled 9 (not a thing).
  // Agnostic: both match → AP 1 (PX's label is ignored there; it lies on void → ignored).
  // Aware: class 3: PA TP; PB touches no class-3 GT, lies on B (a thing, not void) → FP 0.95.
  //   entries (0.9 T), (0.95 F) → AP 0.25 (as in PartlyVoid…). Class 5: GT but no prediction → 0.
  //   Class 7: no GT → NaN, left out of the mean. AP = AP50 = AP25 = (0.25 + 0)/2 = 0.125.
  std::vector<uint32_t> gt(600, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 400, 5002);
  Scene s{gt, {pred(range(0, 200), 0.9, 3), pred(range(200, 400), 0.95, 3), pred(range(400, 600), 0.99, 9)}};
  ApOptions ca = agnostic({3, 5, 7});
  ApResult r_ca = evaluate_instances({s}, ca);
  expect_all_thresholds(r_ca, 1.0, "agnostic");
  ApOptions aware = ca;
  aware.class_agnostic = false;
  ApResult r = evaluate_instances({s}, aware);
  ASSERT_EQ(r.classes.size(), 3u);
  EXPECT_EQ(r.classes[0].label, 3);
  for (size_t t = 0; t < r.thresholds.size(); ++t) {
    EXPECT_NEAR(r.classes[0].ap[t], 0.25, 1e-12);
    EXPECT_EQ(r.classes[1].ap[t], 0.0);
    EXPECT_TRUE(std::isnan(r.classes[2].ap[t]));
  }
  EXPECT_NEAR(r.ap, 0.125, 1e-12);
  EXPECT_NEAR(r.ap50, 0.125, 1e-12);
  EXPECT_NEAR(r.ap25, 0.125, 1e-12);
  EXPECT_EQ(r.predictions_bad_label, 1u);
  // Diagnostics: only A is matched (in its class pass; B has no class-5 prediction). PB is a
  // fragment of B, but B is unmatched, so fragmentation = A's one fragment / 1.
  EXPECT_EQ(r.diagnostics.matched_gt, 1u);
  EXPECT_DOUBLE_EQ(r.diagnostics.fragmentation, 1.0);
}

TEST(EvalAp, ClassAwareRightMaskWrongLabelIsAMissAndAFalsePositive) {
  // Things {3, 5, 7}. GT A = [0,200) class 3 (3001), B = [200,400) class 5 (5002), C = [400,600) class 5
  // (5003). P1 = exactly A but labelled 5 (0.9), P2 = B labelled 5 (0.8), P3 = C labelled 5 (0.7).
  // Class 3: A has GT but no class-3 prediction → a hard miss, AP 0 at every threshold.
  // Class 5: P1 matches no class-5 GT and lies on A, which is a thing (not void) of another class, so
  //   nothing of it is ignorable → FP 0.9. Entries 0.7T 0.8T 0.9F, no miss:
  //   s=.7: tp 2 fp 1 fn 0 → p 2/3 r 1; s=.8: tp 1 fp 1 fn 1 → p 1/2 r 1/2; s=.9: p 0 r 0; (1, 0)
  //   r = [1, 1/2, 0, 0] → widths [1/4, 1/2, 1/4, 0] → AP = 1/6 + 1/4 = 5/12.
  // Class 7: no GT → NaN, left out. Mean (0 + 5/12)/2 = 5/24 for AP, AP50 and AP25 alike.
  std::vector<uint32_t> gt(800, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 400, 5002);
  paint(gt, 400, 600, 5003);
  Scene s{gt, {pred(range(0, 200), 0.9, 5), pred(range(200, 400), 0.8, 5), pred(range(400, 600), 0.7, 5)}};
  ApOptions aware = agnostic({3, 5, 7});
  aware.class_agnostic = false;
  const ApResult r = evaluate_instances({s}, aware);
  ASSERT_EQ(r.classes.size(), 3u);
  for (size_t t = 0; t < r.thresholds.size(); ++t) {
    EXPECT_EQ(r.classes[0].ap[t], 0.0) << r.thresholds[t];
    EXPECT_NEAR(r.classes[1].ap[t], 5.0 / 12.0, 1e-12) << r.thresholds[t];
    EXPECT_TRUE(std::isnan(r.classes[2].ap[t]));
    EXPECT_EQ(r.classes[0].counts[t].hard_fn, 1u);
    EXPECT_EQ(r.classes[0].counts[t].predictions, 0u);
    EXPECT_EQ(r.classes[1].counts[t].tp, 2u);
    EXPECT_EQ(r.classes[1].counts[t].fp, 1u);
    EXPECT_EQ(r.classes[1].counts[t].ignored, 0u);
    EXPECT_EQ(r.classes[1].counts[t].predictions, 3u);
  }
  EXPECT_NEAR(r.ap, 5.0 / 24.0, 1e-12);
  EXPECT_NEAR(r.ap50, 5.0 / 24.0, 1e-12);
  EXPECT_NEAR(r.ap25, 5.0 / 24.0, 1e-12);
  // Class-agnostic the same masks are all TPs → 1.
  expect_all_thresholds(evaluate_instances({s}, agnostic({3, 5, 7})), 1.0, "agnostic");

  // What is ignorable is decided per class too. S = [600,690) class 3 (3004, 90 vertices: too small, not
  // a GT); P4 = [600,700) (90 on S, 10 void; 0.95).
  // P4 labelled 5: S is not of its class, so only the void counts: share 10/100 <= every th → FP 0.95
  //   in class 5. Entries 0.7T 0.8T 0.9F 0.95F: s=.7: p 1/2 r 1; s=.8: p 1/3 r 1/2; s=.9, .95: p 0 r 0;
  //   (1, 0): r = [1, 1/2, 0, 0, 0] → widths [1/4, 1/2, 1/4, 0, 0] → AP = 1/8 + 1/6 = 7/24. Mean 7/48.
  // P4 labelled 3: IoU with S is 0.9 (a "match" with a GT that does not count, up to th 0.85), and at 0.9
  //   its ignorable share (10 void + 90 on a small class-3 GT)/100 = 1 > th → ignored: classes as before.
  paint(gt, 600, 690, 3004);
  Scene s5 = s, s3 = s;
  s5.gt_ids = s3.gt_ids = gt;
  s5.predictions.push_back(pred(range(600, 700), 0.95, 5));
  s3.predictions.push_back(pred(range(600, 700), 0.95, 3));
  const ApResult r5 = evaluate_instances({s5}, aware), r3 = evaluate_instances({s3}, aware);
  for (size_t t = 0; t < r.thresholds.size(); ++t) {
    EXPECT_NEAR(r5.classes[1].ap[t], 7.0 / 24.0, 1e-12) << r.thresholds[t];
    EXPECT_EQ(r5.classes[1].counts[t].fp, 2u);
    EXPECT_NEAR(r3.classes[1].ap[t], 5.0 / 12.0, 1e-12) << r.thresholds[t];
    EXPECT_EQ(r3.classes[0].ap[t], 0.0);
    EXPECT_EQ(r3.classes[0].counts[t].fp, 0u);
  }
  EXPECT_NEAR(r5.ap25, 7.0 / 48.0, 1e-12);
  EXPECT_NEAR(r3.ap25, 5.0 / 24.0, 1e-12);
  EXPECT_EQ(r3.classes[0].counts[8].ignored, 1u);  // th 0.90: no "match" with S, then ignored
  EXPECT_EQ(r3.classes[0].counts[0].ignored, 0u);  // th 0.50: it "matches" S, neither counted nor ignored
}

TEST(EvalAp, ClassAwarePooledOverScenesPerClass) {
  // Things {3, 5}. Scene 1: A class 3 [0,200) with P = A labelled 3 (0.9). Scene 2: B class 3 [0,200)
  // with F = [0,150) ∪ [200,300) labelled 3 (0.95): IoU 150/(200+250−150) = 1/2 → no match at 0.5, a TP
  // at 0.25; and D class 5 [200,400) with Q = D labelled 5 (0.8).
  // Class 3 at 0.5: entries 0.9T 0.95F, 1 miss → s=.9: p 1/2 r 1/2; s=.95: p 0 r 0; (1, 0) → widths
  //   [1/4, 1/4, 0] → 1/8; at 0.25 both TPs → 1. Class 5: 1 everywhere. Pooled per class, then averaged:
  //   AP50 = (1/8 + 1)/2 = 9/16, AP25 = 1. (F's 100 vertices on D are not void for class 3: the FP stays.)
  std::vector<uint32_t> g1(300, 0), g2(500, 0);
  paint(g1, 0, 200, 3001);
  paint(g2, 0, 200, 3001);
  paint(g2, 200, 400, 5002);
  ApOptions aware = agnostic({3, 5});
  aware.class_agnostic = false;
  const ApResult r = evaluate_instances(
      {Scene{g1, {pred(range(0, 200), 0.9, 3)}},
       Scene{g2, {pred(cat(range(0, 150), range(200, 300)), 0.95, 3), pred(range(200, 400), 0.8, 5)}}},
      aware);
  EXPECT_NEAR(r.classes[0].ap[kThresholdAp50], 0.125, 1e-12);
  EXPECT_NEAR(r.classes[0].ap[kThresholdAp25], 1.0, 1e-12);
  EXPECT_NEAR(r.ap50, 9.0 / 16.0, 1e-12);
  EXPECT_NEAR(r.ap25, 1.0, 1e-12);
  ASSERT_EQ(r.scenes.size(), 2u);
  EXPECT_EQ(r.scenes[1].gt, 2u);
  EXPECT_EQ(r.scenes[1].matched[kThresholdAp50], 1u);
  EXPECT_EQ(r.scenes[1].matched[kThresholdAp25], 2u);
}

TEST(EvalAp, PooledOverScenesNotAveraged) {
  // Scene 1: GT A, P = A (0.9). Scene 2: GT B = [0,1000), F = [0,150) (0.95): B missed, F an FP.
  // Per-scene AP would be (1 + 0)/2 = 0.5; pooled entries (0.9 T), (0.95 F), 1 miss:
  //   s=0.9: tp 1, fp 1, fn 1 → p .5, r .5; s=0.95: tp 0, fp 1, fn 2 → p 0, r 0; (1, 0).
  //   r = [.5, 0, 0] → widths [.25, .25, 0] → AP = .5·.25 = 0.125.
  std::vector<uint32_t> g1(300, 0), g2(1000, 3001);
  paint(g1, 0, 200, 3001);
  ApResult r =
      evaluate_instances({Scene{g1, {pred(range(0, 200), 0.9)}}, Scene{g2, {pred(range(0, 150), 0.95)}}}, agnostic());
  expect_all_thresholds(r, 0.125, "pooled");
}

TEST(EvalAp, GtWithoutPredictionsIsZeroAndMergeErrors) {
  std::vector<uint32_t> gt(1000, 0);
  paint(gt, 0, 200, 3001);
  paint(gt, 200, 400, 3002);
  paint(gt, 400, 800, 3003);
  EXPECT_EQ(evaluate_instances({Scene{gt, {}}}, agnostic()).ap, 0.0);
  // M = A ∪ B (0.9): IoU 200/400 = 0.5 with each → no match at 0.5; covers all of A and of B →
  // one merge error. C (400): PC = [400,700) (IoU .75, TP), PF = [700,800) (wholly on C, IoU .25,
  // no match: an FP) → C has 2 fragments, the only matched GT → fragmentation 2.
  ApResult r = evaluate_instances(
      {Scene{gt, {pred(range(0, 400), 0.9), pred(range(400, 700), 0.8), pred(range(700, 800), 0.7)}}}, agnostic());
  EXPECT_EQ(r.diagnostics.merge_errors, 1u);
  EXPECT_EQ(r.diagnostics.matched_gt, 1u);
  EXPECT_DOUBLE_EQ(r.diagnostics.fragmentation, 2.0);
}

TEST(EvalAp, RejectsMalformedInput) {
  std::vector<uint32_t> gt(200, 3001);
  EXPECT_THROW(evaluate_instances({Scene{gt, {pred({0, 200}, 0.5)}}}, agnostic()), Error);  // out of range
  EXPECT_THROW(evaluate_instances({Scene{gt, {pred({1, 1}, 0.5)}}}, agnostic()), Error);    // repeated
  EXPECT_THROW(evaluate_instances({Scene{gt, {pred({1}, NAN)}}}, agnostic()), Error);       // score
  Prediction both = pred({1}, 0.5);
  both.bitset.assign(200, true);
  EXPECT_THROW(evaluate_instances({Scene{gt, {both}}}, agnostic()), Error);
  Prediction short_bits;
  short_bits.bitset.assign(199, true);
  EXPECT_THROW(evaluate_instances({Scene{gt, {short_bits}}}, agnostic()), Error);
  EXPECT_THROW(evaluate_instances({Scene{gt, {}}}, agnostic({0})), Error);  // label 0
  EXPECT_THROW(evaluate_instances({Scene{gt, {}}}, agnostic({})), Error);
}

// ---- mapping -------------------------------------------------------------------------------------

TEST(EvalMapping, NearestPointMatchesBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> pts(3 * 1000), qs(3 * 500);
  for (float& x : pts) x = u(rng);
  for (float& x : qs) x = u(rng) * 1.5f;  // some queries outside the cloud
  std::vector<uint32_t> nn = nearest_points(pts, qs);
  for (size_t q = 0; q < 500; ++q) {
    double best = 1e300;
    uint32_t bi = 0;
    for (uint32_t p = 0; p < 1000; ++p) {
      double d = 0;
      for (int k = 0; k < 3; ++k) {
        double diff = double(qs[3 * q + k]) - double(pts[3 * p + k]);
        d += diff * diff;
      }
      if (d < best) best = d, bi = p;
    }
    EXPECT_EQ(nn[q], bi) << "query " << q;
  }
}

TEST(EvalMapping, TiesGoToLowestIndexAndDuplicatesAreFine) {
  // Two columns of points (x = −1 even indices, x = +1 odd, y = index/2): a query at x = 0 is
  // equidistant from a pair and must get the lower index; a query near three copies of one point
  // gets the first copy.
  std::vector<float> pts;
  for (int i = 0; i < 40; ++i) pts.insert(pts.end(), {float(i % 2 == 0 ? -1 : 1), float(i / 2), 0.f});
  std::vector<float> qs = {0.f, 0.f, 0.f, 0.f, 5.f, 0.f, 1.f, 7.f, 0.f};
  std::vector<uint32_t> nn = nearest_points(pts, qs);
  EXPECT_EQ(nn[0], 0u);   // (−1,0) and (1,0) both at distance 1
  EXPECT_EQ(nn[1], 10u);  // (−1,5) index 10, (1,5) index 11
  EXPECT_EQ(nn[2], 15u);  // (1,7)
  std::vector<float> dup = {0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  std::vector<float> q1 = {1.1f, 1.f, 1.f};
  EXPECT_EQ(nearest_points(dup, q1)[0], 1u);
  EXPECT_THROW(nearest_points({}, q1), Error);
  EXPECT_TRUE(nearest_points({}, {}).empty());
}

TEST(EvalMapping, ManyExactTiesMatchBruteForceLowestIndex) {
  // Integer grid points in [0,4]³, each three times, shuffled; queries on the half-integer grid are
  // equidistant from up to 8 grid points × 3 copies, all exactly representable: every answer must be
  // the lowest index among the exact nearest (this fails if nanoflann is left to drop equal distances).
  std::mt19937 rng(5);
  std::vector<std::array<float, 3>> cells;
  for (int c = 0; c < 3; ++c)
    for (int x = 0; x < 5; ++x)
      for (int y = 0; y < 5; ++y)
        for (int z = 0; z < 5; ++z) cells.push_back({float(x), float(y), float(z)});
  std::shuffle(cells.begin(), cells.end(), rng);
  std::vector<float> pts, qs;
  for (auto& c : cells) pts.insert(pts.end(), c.begin(), c.end());
  for (int x = 0; x < 9; ++x)
    for (int y = 0; y < 9; ++y)
      for (int z = 0; z < 9; ++z) qs.insert(qs.end(), {x * 0.5f, y * 0.5f, z * 0.5f});
  std::vector<uint32_t> nn = nearest_points(pts, qs);
  const size_t np = pts.size() / 3;
  for (size_t q = 0; q < qs.size() / 3; ++q) {
    double best = 1e300;
    uint32_t bi = 0;
    for (uint32_t p = 0; p < np; ++p) {
      double d = 0;
      for (int k = 0; k < 3; ++k)
        d += (double(qs[3 * q + k]) - pts[3 * p + k]) * (double(qs[3 * q + k]) - pts[3 * p + k]);
      if (d < best) best = d, bi = p;
    }
    ASSERT_EQ(nn[q], bi) << "query " << q;
  }
}

TEST(EvalMapping, TransferAndSegmentSmoothing) {
  // Points on the x axis at 0..5; vertices at x = 0.1, 0.9, 2.2, 2.9, 4.6, 5.4 → nearest 0, 1, 2, 3, 5, 5.
  std::vector<float> pts, verts;
  for (int i = 0; i < 6; ++i) pts.insert(pts.end(), {float(i), 0.f, 0.f});
  for (float x : {0.1f, 0.9f, 2.2f, 2.9f, 4.6f, 5.4f}) verts.insert(verts.end(), {x, 0.f, 0.f});
  Prediction p = pred({0, 2, 5}, 0.7, 4);  // points 0, 2, 5
  std::vector<Prediction> mapped = map_to_mesh({p}, pts, verts, {}, {true, false});
  ASSERT_EQ(mapped.size(), 1u);
  EXPECT_EQ(mapped[0].bitset, (std::vector<bool>{true, false, true, false, true, true}));
  EXPECT_EQ(mapped[0].score, 0.7);
  EXPECT_EQ(mapped[0].label, 4);
  // Segments {0,1,2} id 7, {3,4,5} id 2: first has 2/3 set (> .5) → all set; second has 2/3 → all set.
  // Segments {0,1} id 7, {2,3} id 9, {4,5} id 2: 1/2 (not > .5) → cleared, 1/2 → cleared, 2/2 → set.
  std::vector<uint32_t> seg_a = {7, 7, 7, 2, 2, 2}, seg_b = {7, 7, 9, 9, 2, 2};
  EXPECT_EQ(map_to_mesh({p}, pts, verts, seg_a)[0].bitset, std::vector<bool>(6, true));
  EXPECT_EQ(map_to_mesh({p}, pts, verts, seg_b)[0].bitset, (std::vector<bool>{false, false, false, false, true, true}));
  // Both switches off: identity; smoothing alone works on masks already over the vertices.
  EXPECT_EQ(mask_indices(map_to_mesh({p}, pts, pts, {}, {false, false})[0], 6), (std::vector<uint32_t>{0, 2, 5}));
  // Smoothing alone, mask {0, 1, 5} over the vertices with seg_b: 2/2 → set, 0/2, 1/2 → cleared.
  EXPECT_EQ(map_to_mesh({pred({0, 1, 5}, 0.7)}, pts, pts, seg_b, {false, true})[0].bitset,
            (std::vector<bool>{true, true, false, false, false, false}));
  EXPECT_THROW(map_to_mesh({p}, pts, verts, {}), Error);  // smoothing on but no segments
  EXPECT_THROW(map_to_mesh({p}, pts, std::vector<float>(9, 0.f), {}, {false, false}), Error);
}

TEST(EvalMapping, MappedPredictionsEvaluate) {
  // End to end: a 20×20 vertex grid split into two GT halves (x < 10 and x >= 10); points on a grid
  // twice as fine, offset by 0.01, so vertex (X, Y) has nearest point (2X, 2Y). The prediction holds
  // the points with x < 19, i.e. exactly the left-half vertices after the transfer (smoothing keeps
  // them: each segment is a half row). Entries (0.8 T) and one miss → p 1, r 1/2 → AP50 = 1/2.
  std::vector<float> verts, pts;
  std::vector<uint32_t> gt, seg;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      verts.insert(verts.end(), {float(x), float(y), 0.f});
      gt.push_back(x < 10 ? 3001 : 3002);
      seg.push_back(uint32_t(y * 2 + (x < 10 ? 0 : 1)));
    }
  Prediction p;
  p.score = 0.8;
  for (int y = 0; y < 40; ++y)
    for (int x = 0; x < 40; ++x) {
      if (x < 19) p.vertices.push_back(uint32_t(pts.size() / 3));
      pts.insert(pts.end(), {x * 0.5f + 0.01f, y * 0.5f + 0.01f, 0.f});
    }
  std::vector<Prediction> mapped = map_to_mesh({p}, pts, verts, seg);
  EXPECT_EQ(mask_indices(mapped[0], 400).size(), 200u);
  ApResult r = evaluate_instances({Scene{gt, mapped}}, agnostic());
  EXPECT_NEAR(r.ap50, 0.5, 1e-12);
}

}  // namespace
}  // namespace esam::eval
