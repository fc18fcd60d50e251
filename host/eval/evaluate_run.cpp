// Run vs ground truth (see evaluate_run.h).
#include "eval/evaluate_run.h"

#include <algorithm>
#include <map>
#include <unordered_set>

#include "esam/error.h"
#include "eval/mapping.h"

namespace esam::eval {

EvalReport evaluate_run(const RunResult& run, const GroundTruth& gt, const EvalOptions& options) {
  constexpr const char* where = "eval::evaluate_run";
  const size_t nv = gt.num_vertices();
  require(gt.vertices_xyz.size() == 3 * nv, where, "ground truth: vertex and id counts differ");
  EvalReport rep;
  rep.pred_dir = run.dir;
  rep.gt_source = gt.source;
  rep.class_aware = options.class_aware;
  rep.nearest_neighbour = options.nearest_neighbour;
  rep.min_region_size = options.min_region_size;
  rep.num_points = run.num_points();
  rep.num_vertices = nv;
  rep.predictions = run.predictions.size();
  rep.class_names = gt.class_names;
  require(options.nearest_neighbour || run.num_points() == nv, where,
          "--no-mapping needs the run's points to be the GT vertices, but " + run.dir + " has " +
              std::to_string(run.num_points()) + " points and the GT " + std::to_string(nv) + " vertices");
  require(!options.nearest_neighbour || run.num_points() > 0 || run.predictions.empty(), where,
          run.dir + ": instances but no points to map from");

  MappingOptions mapping;
  mapping.nearest_neighbour = options.nearest_neighbour;
  mapping.segment_smoothing = options.segment_smoothing && !gt.segments.empty();
  rep.segment_smoothing = mapping.segment_smoothing;
  if (options.segment_smoothing && gt.segments.empty())
    rep.notes.push_back("ground truth has no segments: segment smoothing skipped");
  if (!gt.segments.empty()) rep.num_segments = std::unordered_set<uint32_t>(gt.segments.begin(), gt.segments.end()).size();

  if (options.class_aware && !run.predictions.empty() &&
      std::all_of(run.predictions.begin(), run.predictions.end(), [](const Prediction& p) { return p.label == 0; }))
    rep.notes.push_back("every predicted label is 0 (a class-agnostic run): class-aware scoring drops them all");

  Scene scene;
  scene.gt_ids = gt.gt_ids;
  // A run with no points has no instances either (checked above); nothing to map then.
  if (!run.predictions.empty())
    scene.predictions = map_to_mesh(run.predictions, run.points_xyz, gt.vertices_xyz, gt.segments, mapping);
  for (const Prediction& p : scene.predictions)
    if (mask_indices(p, nv).empty()) ++rep.predictions_empty;

  // GT instance counts as the evaluator sees them: distinct thing ids.
  std::map<uint32_t, uint64_t> sizes;
  const std::unordered_set<int32_t> things(gt.thing_labels.begin(), gt.thing_labels.end());
  for (uint32_t id : gt.gt_ids)
    if (id != 0 && things.count(int32_t(id / kLabelDivisor))) ++sizes[id];
  rep.gt_instances = sizes.size();
  for (auto [id, n] : sizes)
    if (n < options.min_region_size) ++rep.gt_instances_small;

  ApOptions ap;
  ap.thing_labels = gt.thing_labels;
  ap.class_agnostic = !options.class_aware;
  ap.min_region_size = options.min_region_size;
  rep.ap = evaluate_instances({scene}, ap);
  return rep;
}

}  // namespace esam::eval
