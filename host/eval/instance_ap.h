#pragma once
// ScanNet 3D instance-segmentation AP as ESAM reports it (mmdet3d's port of the ScanNet benchmark script,
// called through oneformer3d's UnifiedSegMetric). The decisions — which predictions and GT count, which
// prediction matches which GT, what is a false positive, how the PR curve is integrated — follow that
// script exactly. Everything is counted in mesh vertices. The rules that change the numbers, and why:
//
// * Pooling. All scenes of a split are evaluated together: per class and IoU threshold the scored
//   entries and the misses of every scene are collected first and one PR curve is integrated over
//   them (the script's evaluate_matches over all scans). This is not the mean of per-scene APs: a
//   scene with many confident false positives lowers the precision of every other scene's matches.
//   InstanceEvaluator takes the scenes one at a time (association only, the masks are not kept) so a
//   whole split fits in memory; evaluate_instances is the same for scenes already in memory.
// * GT visiting order (Scene::gt_order). Matching is greedy, GT instance by GT instance, and a
//   prediction taken as the match of an earlier GT is not available to later ones at that threshold,
//   so the order decides who gets a prediction that overlaps two objects above the threshold. That
//   is possible at IoU 0.25 only (above 0.5 a prediction qualifies for at most one GT), so the order
//   moves AP25 and never AP or AP50. The script visits the GT in ascending order of the ids it is given. ESAM gives it
//   the processed data's object ids (instance_mask), so over that layout the order is ascending
//   object id, whatever the class (GtOrder::object_id). Where the GT arrives as ScanNet-encoded ids
//   (1000·class + instance, e.g. the synthetic scenes' instance_mask.bin) the script sees those ids
//   and the order is ascending encoded id (GtOrder::encoded_id). Class-aware matching is per class,
//   where both orders agree, so the order matters in class-agnostic mode only.
// * Prediction order (Scene::predictions). For one GT the script walks the predictions that overlap
//   it in the order the model returned them, not by score; the first unused one above the threshold
//   is the match, so the order also changes which GT a shared prediction serves (again at 0.25 only:
//   above 0.5 the GT keeps the best score and the rest are false positives in any order). The predictions
//   must therefore be given in the model's output order (a run's "model_order", run_loader.h).
// * Class-aware (ApOptions::class_agnostic false). One class per thing label: a prediction is
//   matched only against GT of its own label, so the right mask with the wrong label is a miss of
//   the GT's class and a false positive of the predicted class (its overlap with another class's GT
//   is not void, so it is not ignored). AP is computed per class and averaged over the classes that
//   have GT (NaN-aware); a class with GT and no prediction scores 0. Here a prediction's label is
//   the thing class id itself; a class-aware model's output label k names the k-th thing class, and
//   evaluate_run.h (LabelMode) makes that translation as ESAM's evaluation does. Class-agnostic
//   (ESAM's CA protocol): every thing instance is one class "object" and prediction labels are
//   ignored. ESAM picks the mode from the labels (all 0 in the first scene → class-agnostic); here
//   the caller picks it (`esam eval --class-aware`).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace esam::eval {

// ScanNet GT encoding: per-vertex id = kLabelDivisor * label + instance; 0 = unannotated; ids below
// kLabelDivisor are "groups" (label 0) and, like every vertex whose label is not a thing label, void.
inline constexpr uint32_t kLabelDivisor = 1000;

// One predicted instance. The mask is given in exactly one of two forms (both empty = empty mask):
// a list of vertex indices (any order, no repeats) or one flag per vertex.
struct Prediction {
  std::vector<uint32_t> vertices;
  std::vector<bool> bitset;
  double score = 0.0;  // must be finite
  int32_t label = 0;   // class-aware mode: a thing label (others are dropped, as the script does);
                       // class-agnostic mode: ignored
};

// The order in which the matching visits a scene's GT instances (see the header comment).
enum class GtOrder {
  encoded_id,  // ascending ScanNet id 1000·class + instance
  object_id,   // ascending object number (id % 1000) over all classes; equal numbers by encoded id
};
const char* gt_order_name(GtOrder order);  // "encoded-id" | "object-id"

// One scene: GT over its mesh vertices and the predictions over the same vertex list.
struct Scene {
  std::vector<uint32_t> gt_ids;            // one id per vertex, encoding above
  std::vector<Prediction> predictions;     // in the model's output order: the matching visits them so
  GtOrder gt_order = GtOrder::encoded_id;  // the GT layout's official order (gt_loader.h sets it)
};

struct ApOptions {
  std::vector<int32_t> thing_labels;  // labels (id / 1000) that are instance classes; all > 0
  // true: all thing instances form one class "object" (ESAM's CA protocol; prediction labels ignored).
  // false: one class per thing label; a prediction only matches GT of its own label.
  bool class_agnostic = true;
  // Predictions with fewer vertices are dropped before matching; GT instances with fewer vertices
  // are excluded (not counted as misses; a prediction's overlap with them is "ignorable").
  uint32_t min_region_size = 100;
};

// The script's thresholds, in its order: np.append(np.arange(0.5, 0.95, 0.05), 0.25) — 0.50, 0.55, …,
// 0.90 (9 values, computed as numpy does, so e.g. the third is 0.6000000000000001) then 0.25.
// Every match test is strict: IoU > threshold.
std::vector<double> iou_thresholds();
inline constexpr size_t kThresholdAp50 = 0;    // index of 0.50
inline constexpr size_t kThresholdAp25 = 9;    // index of 0.25
inline constexpr size_t kNumApThresholds = 9;  // AP averages indices 0..8 (0.50 … 0.90)

// What one (class, threshold) pass counted, pooled over scenes.
struct ThresholdCounts {
  uint64_t gt = 0;            // eligible GT instances (thing, >= min_region_size vertices)
  uint64_t predictions = 0;   // predictions of this class kept (>= min_region_size vertices)
  uint64_t tp = 0;            // GT matched (IoU > threshold) by a not-yet-used prediction
  uint64_t fp = 0;            // all false positives = duplicate_fp + unmatched ones not ignored
  uint64_t duplicate_fp = 0;  // a further qualifying prediction on an already matched GT
  uint64_t ignored = 0;       // unmatched predictions whose share on void/small GT exceeds the threshold
  uint64_t hard_fn = 0;       // eligible GT with no match
};

struct ClassAp {
  int32_t label = 0;                    // the thing label; 0 for the single class-agnostic class
  std::vector<double> ap;               // per threshold, in iou_thresholds() order; NaN if the class has no GT
  std::vector<ThresholdCounts> counts;  // same order
  double ap_mean = 0.0;                 // mean of ap[0..8]
};

// Over- and under-segmentation diagnostics (not part of the script; computed over all classes, using
// eligible GT and kept predictions with a valid label):
// * A prediction P is a *fragment* of GT G when more than half of P lies on G: 2·|P∩G| > |P|.
//   fragmentation = (Σ over GT matched at IoU > 0.5 of the number of fragments of that GT)
//                   / (number of those GT). Every matched GT has its matching prediction as a fragment
//   (IoU > 0.5 implies 2·|P∩G| > |P|), so 1.0 means no fragmentation; NaN when nothing matched.
//   In class-aware mode "matched" means matched in its own class pass; fragments may have any label.
// * A prediction is a *merge error* when it covers more than half of each of at least two GT
//   instances: 2·|P∩G| > |G| for >= 2 eligible GT G (any labels).
struct Diagnostics {
  uint64_t matched_gt = 0;  // eligible GT matched at IoU > 0.5
  uint64_t fragments = 0;   // Σ fragments over those GT
  double fragmentation = 0.0;
  uint64_t merge_errors = 0;
};

// What one scene contributed to a pooled evaluation (all classes together).
struct SceneCounts {
  uint64_t gt = 0;                // eligible GT instances
  uint64_t predictions_kept = 0;  // predictions that entered the matching
  std::vector<uint64_t> matched;  // per threshold (iou_thresholds() order): GT matched by a prediction
};

struct ApResult {
  std::vector<double> thresholds;  // iou_thresholds()
  std::vector<ClassAp> classes;    // one (label 0) when class-agnostic, else one per thing label, in order
  // NaN-aware means over classes (the script's compute_averages): classes without GT are left out.
  double ap = 0.0, ap50 = 0.0, ap25 = 0.0;
  uint64_t predictions_kept = 0;
  uint64_t predictions_too_small = 0;  // fewer than min_region_size vertices
  uint64_t predictions_bad_label = 0;  // class-aware: label not a thing label
  Diagnostics diagnostics;
  std::vector<SceneCounts> scenes;  // one per scene, in the order given
};

// Pooled evaluation fed one scene at a time. Throws esam::Error on malformed input (mask index out of
// range or repeated, bitset of the wrong size, both mask forms given, non-finite score; bad thing labels
// in the constructor).
class InstanceEvaluator {
 public:
  explicit InstanceEvaluator(const ApOptions& options);
  ~InstanceEvaluator();
  InstanceEvaluator(InstanceEvaluator&&) noexcept;
  InstanceEvaluator& operator=(InstanceEvaluator&&) noexcept;
  // The scene's GT–prediction overlaps are computed now; its masks are not kept.
  void add_scene(const Scene& scene);
  size_t num_scenes() const;
  // Matching and AP over every scene added so far.
  ApResult result() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// Evaluates all scenes together (an InstanceEvaluator over `scenes`).
ApResult evaluate_instances(const std::vector<Scene>& scenes, const ApOptions& options);

// The prediction's mask as sorted vertex indices / as flags, validated against num_vertices.
std::vector<uint32_t> mask_indices(const Prediction& p, size_t num_vertices);
std::vector<bool> mask_bits(const Prediction& p, size_t num_vertices);

// The script's precision–recall integration for one class: entries are (score, is_true_positive),
// hard_fn the GT never matched. Sorted by score ascending; at each distinct score s the point
// (p, r) counts entries with score >= s as detections; an artificial (p=1, r=0) point is appended;
// AP = Σᵢ pᵢ·(rᵢ₋₁ − rᵢ₊₁)/2 with r₋₁ := r₀ and r after the last := 0 (raw curve, no envelope).
// No entries at all gives 0 (the script would fail there; every GT is then a miss).
struct ScoredEntry {
  double score;
  bool true_positive;
};
double integrate_precision_recall(std::vector<ScoredEntry> entries, uint64_t hard_fn);

}  // namespace esam::eval
