#pragma once
// `esam eval --scenes`: a whole split scored as one pooled evaluation. RUNS/<scene>/ holds one
// `esam run` result per scene (as `esam run --scenes … --out RUNS` writes them) and the GT root many
// scenes' ground truth (gt_loader.h: the ESAM processed layout, or a folder of synthetic scenes). Each
// scene is mapped and associated on its own (evaluate_run.h, InstanceEvaluator::add_scene), then AP,
// AP50 and AP25 are computed once over the predictions and GT of all scenes — not the mean of
// per-scene APs, which would weigh a scene of two objects like one of fifty.
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "eval/evaluate_run.h"
#include "eval/gt_loader.h"
#include "eval/instance_ap.h"

namespace esam::eval {

struct SplitOptions {
  std::string scenes = "all";  // "all" (every scene of the GT root) or comma-separated scene names
  GtOptions gt;                // label set and stuff ids (GtOptions::scene is not used)
  EvalOptions eval;
  // Called before each scene is read (index from 0, count, name); e.g. a progress line.
  std::function<void(size_t, size_t, const std::string&)> progress;
};

struct SplitReport {
  ApResult ap;                                // pooled; ap.scenes[i] are the counts of scenes[i]
  std::string pred_root, gt_root, gt_layout;  // layout "processed" | "synthetic"
  std::string label_set;                      // processed layout: scannet200 | scannet20
  bool class_aware = false, nearest_neighbour = false;
  LabelMode labels = LabelMode::thing_index;
  GtOrder gt_order = GtOrder::encoded_id;
  uint32_t min_region_size = 0;
  std::vector<SceneSummary> scenes;  // in evaluation order (ascending name for "all", else as listed)
  size_t scenes_smoothed = 0;        // scenes whose GT had segments (smoothing applied)
  size_t scenes_model_order = 0;     // runs that carried model_order
  size_t predictions = 0, predictions_empty = 0;
  uint64_t gt_instances = 0, gt_instances_small = 0;
  std::map<int32_t, std::string> class_names;
  std::vector<std::string> notes;
};

// The scenes to evaluate. "all": every scene of the GT; each must have a run folder RUNS/<scene>/ and
// every run folder in RUNS (a sub-folder holding instances.json) must be a scene of the GT. A list:
// each name must be a GT scene with a run folder (other run folders are ignored). Throws esam::Error
// naming the scene(s) and folders otherwise, and on an empty or repeated name.
std::vector<std::string> select_split_scenes(const GtSplit& gt, const std::string& pred_root,
                                             const std::string& scenes);

// Throws esam::Error as select_split_scenes, and for a scene whose files are bad (the loaders' errors,
// prefixed with the scene's name), whose thing classes differ from the first scene's, or whose run does
// not fit its GT (e.g. --no-mapping with point and vertex counts that differ).
SplitReport evaluate_split(const std::string& pred_root, const std::string& gt_root, const SplitOptions& options = {});

}  // namespace esam::eval
