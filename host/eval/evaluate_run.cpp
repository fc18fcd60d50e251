// Run vs ground truth (see evaluate_run.h).
#include "eval/evaluate_run.h"

#include <algorithm>
#include <map>
#include <unordered_set>

#include "esam/error.h"
#include "eval/mapping.h"

namespace esam::eval {

const char* label_mode_name(LabelMode mode) { return mode == LabelMode::class_id ? "class-id" : "thing-index"; }

ApOptions ap_options(const std::vector<int32_t>& thing_labels, const EvalOptions& options) {
  ApOptions ap;
  ap.thing_labels = thing_labels;
  ap.class_agnostic = !options.class_aware;
  ap.min_region_size = options.min_region_size;
  return ap;
}

Scene prepare_scene(const RunResult& run, const GroundTruth& gt, const EvalOptions& options, SceneSummary& sum) {
  constexpr const char* where = "eval::evaluate_run";
  const size_t nv = gt.num_vertices();
  require(gt.vertices_xyz.size() == 3 * nv, where, "ground truth: vertex and id counts differ");
  sum.pred_dir = run.dir;
  sum.gt_source = gt.source;
  sum.num_points = run.num_points();
  sum.num_vertices = nv;
  sum.predictions = run.predictions.size();
  sum.model_order = run.model_order_given;
  require(options.nearest_neighbour || run.num_points() == nv, where,
          "--no-mapping needs the run's points to be the GT vertices, but " + run.dir + " has " +
              std::to_string(run.num_points()) + " points and the GT " + std::to_string(nv) + " vertices");
  require(!options.nearest_neighbour || run.num_points() > 0 || run.predictions.empty(), where,
          run.dir + ": instances but no points to map from");

  MappingOptions mapping;
  mapping.nearest_neighbour = options.nearest_neighbour;
  mapping.segment_smoothing = options.segment_smoothing && !gt.segments.empty();
  sum.segment_smoothing = mapping.segment_smoothing;
  if (options.segment_smoothing && gt.segments.empty())
    sum.notes.push_back("ground truth has no segments: segment smoothing skipped");
  if (!gt.segments.empty())
    sum.num_segments = std::unordered_set<uint32_t>(gt.segments.begin(), gt.segments.end()).size();

  std::vector<Prediction> predictions = predictions_in_model_order(run);
  if (options.class_aware && !predictions.empty() &&
      std::all_of(predictions.begin(), predictions.end(), [](const Prediction& p) { return p.label == 0; })) {
    if (options.labels == LabelMode::class_id) {
      sum.notes.push_back("every predicted label is 0 (a class-agnostic run): class-aware scoring drops them all");
    } else {
      const int32_t first = gt.thing_labels.empty() ? 0 : gt.thing_labels.front();
      auto name = gt.class_names.find(first);
      sum.notes.push_back(
          "every predicted label is 0 (a class-agnostic run?): class-aware scoring reads label 0 as the "
          "first thing class, " +
          std::to_string(first) + (name != gt.class_names.end() ? " " + name->second : std::string()));
    }
  }
  if (options.class_aware && options.labels == LabelMode::thing_index)
    for (Prediction& p : predictions)
      p.label = p.label >= 0 && size_t(p.label) < gt.thing_labels.size() ? gt.thing_labels[size_t(p.label)] : -1;

  Scene scene;
  scene.gt_ids = gt.gt_ids;
  scene.gt_order = options.gt_order.value_or(gt.gt_order);
  sum.gt_order = scene.gt_order;
  // A run with no points has no instances either (checked above); nothing to map then.
  if (!predictions.empty())
    scene.predictions = map_to_mesh(predictions, run.points_xyz, gt.vertices_xyz, gt.segments, mapping);
  for (const Prediction& p : scene.predictions)
    if (mask_indices(p, nv).empty()) ++sum.predictions_empty;

  // GT instance counts as the evaluator sees them: distinct thing ids.
  std::map<uint32_t, uint64_t> sizes;
  const std::unordered_set<int32_t> things(gt.thing_labels.begin(), gt.thing_labels.end());
  for (uint32_t id : gt.gt_ids)
    if (id != 0 && things.count(int32_t(id / kLabelDivisor))) ++sizes[id];
  sum.gt_instances = sizes.size();
  for (auto [id, n] : sizes)
    if (n < options.min_region_size) ++sum.gt_instances_small;
  return scene;
}

EvalReport evaluate_run(const RunResult& run, const GroundTruth& gt, const EvalOptions& options) {
  SceneSummary sum;
  const Scene scene = prepare_scene(run, gt, options, sum);
  EvalReport rep;
  rep.pred_dir = sum.pred_dir;
  rep.gt_source = sum.gt_source;
  rep.class_aware = options.class_aware;
  rep.labels = options.labels;
  rep.nearest_neighbour = options.nearest_neighbour;
  rep.segment_smoothing = sum.segment_smoothing;
  rep.gt_order = sum.gt_order;
  rep.model_order = sum.model_order;
  rep.min_region_size = options.min_region_size;
  rep.num_points = sum.num_points;
  rep.num_vertices = sum.num_vertices;
  rep.num_segments = sum.num_segments;
  rep.predictions = sum.predictions;
  rep.predictions_empty = sum.predictions_empty;
  rep.gt_instances = sum.gt_instances;
  rep.gt_instances_small = sum.gt_instances_small;
  rep.class_names = gt.class_names;
  rep.notes = sum.notes;
  rep.ap = evaluate_instances({scene}, ap_options(gt.thing_labels, options));
  return rep;
}

}  // namespace esam::eval
