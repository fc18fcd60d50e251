#pragma once
// `esam eval` without the command line: a run directory's instances scored against ground truth —
// 1-NN transfer from the map points to the mesh vertices, segment smoothing, then ScanNet instance AP
// (instance_ap.h) with the GT in the layout's visiting order and the predictions in the model's order.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "eval/gt_loader.h"
#include "eval/instance_ap.h"
#include "eval/run_loader.h"

namespace esam::eval {

// Class-aware mode: what a run's "label" names.
enum class LabelMode {
  // The model's class index k: the k-th thing class of the GT's classes (ascending class id, stuff
  // removed), as ESAM's evaluation maps a class-aware model's label (valid thing ids[k]). Labels
  // outside 0..K-1 are dropped as not a thing class.
  thing_index,
  class_id,  // the class id itself (raw ScanNet id / classes.json id); others are dropped
};
const char* label_mode_name(LabelMode mode);  // "thing-index" | "class-id"

struct EvalOptions {
  bool class_aware = false;                   // false: every thing instance is one class "object" (ESAM's CA protocol)
  LabelMode labels = LabelMode::thing_index;  // class-aware only
  bool nearest_neighbour = true;              // false: the run's points must be the GT vertices, in order
  bool segment_smoothing = true;              // applied when the GT has segments (as ESAM does); a note otherwise
  uint32_t min_region_size = 100;             // ESAM's evaluator uses 100
  std::optional<GtOrder> gt_order;            // overrides the GT layout's visiting order (GroundTruth::gt_order)
};

// What one scene brings to an evaluation, besides its Scene.
struct SceneSummary {
  std::string name;  // split scene name ("" for a single run)
  std::string pred_dir, gt_source;
  size_t num_points = 0, num_vertices = 0, num_segments = 0;
  bool segment_smoothing = false;
  GtOrder gt_order = GtOrder::encoded_id;
  bool model_order = false;         // predictions visited in the run's model_order (false: file order)
  size_t predictions = 0;           // instances in the run
  size_t predictions_empty = 0;     // with no vertex left after mapping and smoothing
  uint64_t gt_instances = 0;        // thing instances in the GT (any size)
  uint64_t gt_instances_small = 0;  // of those, fewer than min_region_size vertices (excluded)
  std::vector<std::string> notes;
};

// The run mapped onto the GT mesh, predictions in model order, labels resolved (class-aware) and the
// GT order chosen: ready for InstanceEvaluator::add_scene. Fills `summary` (name left as is).
// Throws esam::Error on inconsistent inputs (e.g. nearest_neighbour off with P != V).
Scene prepare_scene(const RunResult& run, const GroundTruth& gt, const EvalOptions& options, SceneSummary& summary);

// The ApOptions of an evaluation against GT with these thing labels.
ApOptions ap_options(const std::vector<int32_t>& thing_labels, const EvalOptions& options);

struct EvalReport {
  ApResult ap;
  std::string pred_dir, gt_source;
  bool class_aware = false, nearest_neighbour = false, segment_smoothing = false;
  LabelMode labels = LabelMode::thing_index;
  GtOrder gt_order = GtOrder::encoded_id;
  bool model_order = false;
  uint32_t min_region_size = 0;
  size_t num_points = 0, num_vertices = 0, num_segments = 0;
  size_t predictions = 0;           // instances in the run
  size_t predictions_empty = 0;     // with no vertex left after mapping and smoothing
  uint64_t gt_instances = 0;        // thing instances in the GT (any size)
  uint64_t gt_instances_small = 0;  // of those, fewer than min_region_size vertices (excluded)
  std::map<int32_t, std::string> class_names;
  std::vector<std::string> notes;  // e.g. smoothing skipped for lack of segments
};

// One run against one scene's GT. Throws esam::Error on inconsistent inputs (see prepare_scene).
EvalReport evaluate_run(const RunResult& run, const GroundTruth& gt, const EvalOptions& options = {});

}  // namespace esam::eval
