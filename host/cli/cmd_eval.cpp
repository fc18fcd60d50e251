// `esam eval`: scores an `esam run` result directory against ground truth (a synthetic scene or the
// ESAM processed ScanNet layout) with the ScanNet instance AP as ESAM computes it; with --scenes, a
// folder of per-scene runs against a GT root of many scenes, pooled into one AP (eval/evaluate_split.h);
// with --masks, scores a folder of 2D masks against a synthetic scene's per-frame instance images
// (eval/mask_quality.h).
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "esam/error.h"
#include "eval/evaluate_run.h"
#include "eval/evaluate_split.h"
#include "eval/gt_loader.h"
#include "eval/mask_quality.h"
#include "eval/report.h"
#include "eval/run_loader.h"

namespace esam::cli {
namespace {

struct EvalCliOptions {
  std::string pred, masks, gt, scene, scenes, json_path, labels = "scannet200", gt_order = "layout";
  int min_visible = 100;
  size_t every = 1;
  bool class_aware = false, label_ids = false, no_mapping = false, no_smoothing = false;
  std::vector<int64_t> stuff_ids;
  bool stuff_given = false;
};

void write_json(const std::string& path, const nlohmann::json& j) {
  std::ofstream out(path);
  require(bool(out), "esam eval", path + ": cannot open for writing");
  out << j.dump(2) << "\n";
  require(bool(out), "esam eval", path + ": write failed");
  std::printf("wrote %s\n", path.c_str());
}

int run_mask_eval(const EvalCliOptions& o) {
  eval::MaskQualityOptions m;
  m.min_visible_pixels = o.min_visible;
  m.every = o.every;
  const eval::MaskQuality q = eval::evaluate_mask_quality(o.masks, o.gt, m);
  std::fputs(eval::format_mask_quality(q).c_str(), stdout);
  if (!o.json_path.empty()) write_json(o.json_path, eval::mask_quality_json(q));
  return 0;
}

eval::EvalOptions eval_options(const EvalCliOptions& o) {
  eval::EvalOptions e;
  e.class_aware = o.class_aware;
  e.labels = o.label_ids ? eval::LabelMode::class_id : eval::LabelMode::thing_index;
  e.nearest_neighbour = !o.no_mapping;
  e.segment_smoothing = !o.no_smoothing;
  if (o.gt_order == "object-id") e.gt_order = eval::GtOrder::object_id;
  if (o.gt_order == "encoded-id") e.gt_order = eval::GtOrder::encoded_id;
  return e;
}

int run_split_eval(const EvalCliOptions& o) {
  eval::SplitOptions s;
  s.scenes = o.scenes;
  s.gt.label_set = o.labels;
  if (o.stuff_given) s.gt.stuff_ids = o.stuff_ids;
  s.eval = eval_options(o);
  s.progress = [](size_t k, size_t n, const std::string& name) {
    std::fprintf(stderr, "esam eval: scene %zu of %zu: %s\n", k + 1, n, name.c_str());
  };
  const eval::SplitReport rep = eval::evaluate_split(o.pred, o.gt, s);
  std::fputs(eval::format_split_table(rep).c_str(), stdout);
  if (!o.json_path.empty()) write_json(o.json_path, eval::split_report_json(rep));
  return 0;
}

int run_eval(const EvalCliOptions& o) {
  if (!o.masks.empty()) return run_mask_eval(o);
  require(
      !o.pred.empty(), "esam eval",
      "give --pred RUN (a run directory), --pred RUNS --scenes LIST|all (a split) or --masks DIR (a 2D mask folder)");
  require(!o.label_ids || o.class_aware, "esam eval", "--label-ids applies to --class-aware only");
  if (!o.scenes.empty()) return run_split_eval(o);
  eval::GtOptions g;
  g.scene = o.scene;
  g.label_set = o.labels;
  if (o.stuff_given) g.stuff_ids = o.stuff_ids;
  const eval::GroundTruth gt = eval::load_ground_truth(o.gt, g);
  const eval::RunResult run = eval::load_run(o.pred);
  const eval::EvalReport rep = eval::evaluate_run(run, gt, eval_options(o));
  std::fputs(eval::format_report_table(rep).c_str(), stdout);
  if (!o.json_path.empty()) write_json(o.json_path, eval::report_json(rep));
  return 0;
}

const Command eval_command(50, [](CLI::App& app) -> Command::Run {
  auto o = std::make_shared<EvalCliOptions>();
  auto* sub = app.add_subcommand(
      "eval",
      "Score an `esam run` result against ground truth (ScanNet instance AP, AP50, AP25), or 2D masks (--masks)");
  auto* pred = sub->add_option(
      "--pred", o->pred,
      "Run directory written by `esam run --out`; with --scenes, the folder of per-scene runs RUNS/<scene>/");
  sub->add_option(
         "--masks", o->masks,
         "2D mask quality instead: a mask folder (label PNGs or <frame>/<k>.png folders, e.g. SCENE/masks/sam-like) "
         "or 'segmenter', scored against --gt's per-frame instance images")
      ->excludes(pred);
  sub->add_option("--every", o->every, "--masks: every n-th frame (as esam run --every)");
  sub->add_option("--min-visible", o->min_visible,
                  "--masks: objects with fewer visible pixels in a frame are not counted as visible")
      ->check(CLI::NonNegativeNumber);
  sub->add_option(
         "--gt", o->gt,
         "Synthetic scene directory (or its gt/ folder), or the ScanNet processed root with --scene; with --scenes, "
         "the processed root or a folder of synthetic scenes")
      ->required();
  auto* scene = sub->add_option(
      "--scene", o->scene, "ScanNet layout: the scene name (reads points/<scene>.bin, instance_mask/, semantic_mask/)");
  sub->add_option("--scenes", o->scenes,
                  "Evaluate a split pooled into one AP: comma-separated scene names, or all (every scene of --gt); "
                  "--pred is then RUNS with one run folder RUNS/<scene>/ per scene")
      ->excludes(scene);
  sub->add_option("--gt-order", o->gt_order,
                  "Order the matching visits GT instances in: layout (the layout's official order: object id for the "
                  "processed layout, encoded id for synthetic scenes), object-id or encoded-id")
      ->check(CLI::IsMember({"layout", "object-id", "encoded-id"}));
  sub->add_option("--labels", o->labels,
                  "ScanNet layout: label set of semantic_mask, scannet200 (raw ids) or scannet20 (NYU40)")
      ->check(CLI::IsMember({"scannet200", "scannet20"}));
  sub->add_option("--json", o->json_path,
                  "Also write the numbers (with per-threshold APs and counts) as JSON to this file");
  sub->add_flag(
      "--class-aware", o->class_aware,
      "One class per thing class, predictions by their label (default: class-agnostic, all things one class)");
  sub->add_flag(
      "--label-ids", o->label_ids,
      "--class-aware: the run's labels are class ids (default: the model's class index k = the k-th thing class)");
  sub->add_flag("--no-mapping", o->no_mapping, "Predictions are already over the GT vertices: skip the 1-NN transfer");
  sub->add_flag("--no-smoothing", o->no_smoothing, "Skip the segment smoothing (mean > 0.5 per mesh segment)");
  auto* stuff =
      sub->add_option("--stuff-ids", o->stuff_ids,
                      "Class ids treated as stuff (void), overriding the data's (ScanNet200 default 1 3 = wall, floor)")
          ->delimiter(',');
  return [o, stuff] {
    o->stuff_given = stuff->count() > 0;
    return run_eval(*o);
  };
});

}  // namespace
}  // namespace esam::cli
