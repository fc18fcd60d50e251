#pragma once
// `esam eval` without the command line: a run directory's instances scored against ground truth —
// 1-NN transfer from the map points to the mesh vertices, segment smoothing, then ScanNet instance AP
// (spec §7.6, §9).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "eval/gt_loader.h"
#include "eval/instance_ap.h"
#include "eval/run_loader.h"

namespace esam::eval {

struct EvalOptions {
  bool class_aware = false;        // false: every thing instance is one class "object" (ESAM's CA protocol)
  bool nearest_neighbour = true;   // false: the run's points must be the GT vertices, in order
  bool segment_smoothing = true;   // applied when the GT has segments (as ESAM does); a note otherwise
  uint32_t min_region_size = 100;  // ESAM's evaluator uses 100
};

struct EvalReport {
  ApResult ap;
  std::string pred_dir, gt_source;
  bool class_aware = false, nearest_neighbour = false, segment_smoothing = false;
  uint32_t min_region_size = 0;
  size_t num_points = 0, num_vertices = 0, num_segments = 0;
  size_t predictions = 0;         // instances in the run
  size_t predictions_empty = 0;   // with no vertex left after mapping and smoothing
  uint64_t gt_instances = 0;      // thing instances in the GT (any size)
  uint64_t gt_instances_small = 0;  // of those, fewer than min_region_size vertices (excluded)
  std::map<int32_t, std::string> class_names;
  std::vector<std::string> notes;  // e.g. smoothing skipped for lack of segments
};

// Throws esam::Error on inconsistent inputs (e.g. nearest_neighbour off with P != V).
EvalReport evaluate_run(const RunResult& run, const GroundTruth& gt, const EvalOptions& options = {});

}  // namespace esam::eval
