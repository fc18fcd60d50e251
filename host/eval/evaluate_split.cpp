// A split as one pooled evaluation (see evaluate_split.h).
#include "eval/evaluate_split.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <set>

#include "esam/error.h"
#include "eval/run_loader.h"
#include "io/sequence.h"

namespace esam::eval {
namespace {

namespace fs = std::filesystem;
constexpr const char* kOption = "esam eval --scenes";

std::string name_list(const std::vector<std::string>& names) {
  std::string s;
  const size_t shown = std::min<size_t>(names.size(), 8);
  for (size_t i = 0; i < shown; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > shown) s += " and " + std::to_string(names.size() - shown) + " more";
  return s;
}

std::string scene_count(size_t n) { return std::to_string(n) + (n == 1 ? " scene" : " scenes"); }

}  // namespace

std::vector<std::string> select_split_scenes(const GtSplit& gt, const std::string& pred_root,
                                             const std::string& scenes) {
  require(fs::is_directory(pred_root), kOption,
          pred_root + ": not a directory (--pred RUNS: a folder of per-scene run folders)");
  require(!fs::exists(fs::path(pred_root) / "instances.json"), kOption,
          pred_root +
              " is one run directory; with --scenes, --pred is the folder of per-scene runs RUNS/<scene>/ "
              "(as `esam run --scenes … --out RUNS` writes them)");
  auto has_run = [&](const std::string& s) { return fs::is_directory(fs::path(pred_root) / s); };
  const std::set<std::string> in_gt(gt.scenes.begin(), gt.scenes.end());
  std::vector<std::string> chosen;
  if (scenes == "all") {
    std::vector<std::string> missing, extra;
    for (const std::string& s : gt.scenes)
      if (!has_run(s)) missing.push_back(s);
    for (const auto& e : fs::directory_iterator(pred_root))
      if (e.is_directory() && fs::exists(e.path() / "instances.json") && !in_gt.count(e.path().filename().string()))
        extra.push_back(e.path().filename().string());
    std::sort(extra.begin(), extra.end());
    require(extra.empty(), kOption,
            "all: " + pred_root + " has runs of " + scene_count(extra.size()) + " that the ground truth at " + gt.root +
                " does not have: " + name_list(extra) + " (list the scenes to evaluate explicitly to leave them out)");
    require(missing.empty(), kOption,
            "all: no run folder in " + pred_root + " for " + scene_count(missing.size()) + " of the ground truth at " +
                gt.root + ": " + name_list(missing));
    return gt.scenes;
  }
  std::set<std::string> seen;
  for (const std::string& name : io::split_scene_names(scenes, kOption)) {
    require(seen.insert(name).second, kOption, "scene " + name + " is listed twice");
    require(in_gt.count(name), kOption,
            "unknown scene " + name + ": the ground truth at " + gt.root + " has no such scene (it has " +
                scene_count(gt.scenes.size()) + ", first: " + gt.scenes.front() + ")");
    require(has_run(name), kOption,
            "scene " + name + " has no run: " + (fs::path(pred_root) / name).string() + " is not a directory");
    chosen.push_back(name);
  }
  require(!chosen.empty(), kOption, "no scene given");
  return chosen;
}

SplitReport evaluate_split(const std::string& pred_root, const std::string& gt_root, const SplitOptions& o) {
  const GtSplit split = list_gt_scenes(gt_root);
  const std::vector<std::string> chosen = select_split_scenes(split, pred_root, o.scenes);

  SplitReport rep;
  rep.pred_root = pred_root;
  rep.gt_root = gt_root;
  rep.gt_layout = split.layout;
  rep.label_set = split.layout == "processed" ? o.gt.label_set : "";
  rep.class_aware = o.eval.class_aware;
  rep.labels = o.eval.labels;
  rep.nearest_neighbour = o.eval.nearest_neighbour;
  rep.min_region_size = o.eval.min_region_size;

  std::optional<InstanceEvaluator> evaluator;
  std::vector<int32_t> thing_labels;
  std::string first_scene;
  std::vector<std::string> unsmoothed, file_order;
  for (size_t k = 0; k < chosen.size(); ++k) {
    const std::string& name = chosen[k];
    if (o.progress) o.progress(k, chosen.size(), name);
    SceneSummary sum;
    sum.name = name;
    try {
      const GroundTruth gt = load_split_scene(split, name, o.gt);
      if (!evaluator) {
        thing_labels = gt.thing_labels;
        first_scene = name;
        evaluator.emplace(ap_options(thing_labels, o.eval));
        rep.gt_order = o.eval.gt_order.value_or(gt.gt_order);
      }
      require(gt.thing_labels == thing_labels, "eval::evaluate_split",
              "its thing classes (" + std::to_string(gt.thing_labels.size()) + ", " + gt.source +
                  ") differ from scene " + first_scene + "'s (" + std::to_string(thing_labels.size()) +
                  "): a pooled evaluation needs one class list");
      for (const auto& [id, n] : gt.class_names) rep.class_names.emplace(id, n);
      const RunResult run = load_run((fs::path(pred_root) / name).string());
      const Scene scene = prepare_scene(run, gt, o.eval, sum);
      evaluator->add_scene(scene);
    } catch (const Error& e) {
      fail("esam eval", "scene " + name + ": " + e.what());
    }
    if (sum.segment_smoothing)
      ++rep.scenes_smoothed;
    else if (o.eval.segment_smoothing)
      unsmoothed.push_back(name);
    if (sum.model_order)
      ++rep.scenes_model_order;
    else if (sum.predictions > 1)
      file_order.push_back(name);
    rep.predictions += sum.predictions;
    rep.predictions_empty += sum.predictions_empty;
    rep.gt_instances += sum.gt_instances;
    rep.gt_instances_small += sum.gt_instances_small;
    rep.scenes.push_back(std::move(sum));
  }
  rep.ap = evaluator->result();
  if (!unsmoothed.empty())
    rep.notes.push_back(scene_count(unsmoothed.size()) +
                        " without segments, smoothing skipped there: " + name_list(unsmoothed));
  if (!file_order.empty())
    rep.notes.push_back(scene_count(file_order.size()) +
                        " with runs written before model_order, predictions visited in "
                        "file (score) order: " +
                        name_list(file_order));
  std::set<std::string> other;
  for (const SceneSummary& s : rep.scenes)
    for (const std::string& n : s.notes)
      if (n.rfind("ground truth has no segments", 0) != 0) other.insert(n);
  for (const std::string& n : other) rep.notes.push_back(n);
  return rep;
}

}  // namespace esam::eval
