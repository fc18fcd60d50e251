// Table and JSON of an evaluation (see report.h).
#include "eval/report.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <map>

namespace esam::eval {
namespace {

std::string fmt(const char* f, double x) {
  if (std::isnan(x)) return "   -  ";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

struct ClassNames {
  bool class_aware;
  const std::map<int32_t, std::string>& names;
  std::string operator()(int32_t label) const {
    if (!class_aware) return "object";
    auto it = names.find(label);
    return it != names.end() ? it->second : "class " + std::to_string(label);
  }
};

// JSON numbers: NaN becomes null explicitly (not left to the library's default).
nlohmann::json number(double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); }

nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(number(x));
  return a;
}

struct Table {
  std::string s;
  char line[512];
  template <class... A>
  void add(const char* f, A... a) {
    std::snprintf(line, sizeof line, f, a...);
    s += line;
  }
};

std::string order_line(GtOrder gt, const std::string& predictions) {
  return std::string("GT visited by ") + (gt == GtOrder::object_id ? "ascending object id" : "ascending encoded id") +
         "; predictions " + predictions;
}

// The pooled numbers: the AP rows (and per class), the counts, the diagnostics and the AP per threshold.
void add_ap_body(Table& t, const ApResult& r, const ClassNames& names, uint64_t gt_instances, uint64_t gt_small,
                 uint32_t min_region, size_t predictions, size_t predictions_empty) {
  const Diagnostics& d = r.diagnostics;
  t.add("\n  %-22s %7s %7s %7s\n", "", "AP", "AP50", "AP25");
  t.add("  %-22s %7s %7s %7s\n", "all", fmt("%7.4f", r.ap).c_str(), fmt("%7.4f", r.ap50).c_str(),
        fmt("%7.4f", r.ap25).c_str());
  if (names.class_aware) {
    for (const ClassAp& c : r.classes) {
      const ThresholdCounts& n = c.counts[kThresholdAp50];
      if (n.gt == 0 && n.predictions == 0) continue;  // a class absent from the GT and from the predictions
      const std::string name = std::to_string(c.label) + " " + names(c.label);
      t.add("  %-22.22s %7s %7s %7s   GT %llu, predictions %llu\n", name.c_str(), fmt("%7.4f", c.ap_mean).c_str(),
            fmt("%7.4f", c.ap[kThresholdAp50]).c_str(), fmt("%7.4f", c.ap[kThresholdAp25]).c_str(),
            (unsigned long long)n.gt, (unsigned long long)n.predictions);
    }
  }
  t.add("\n  GT instances        %6llu  (%llu below %u vertices, excluded)\n", (unsigned long long)gt_instances,
        (unsigned long long)gt_small, min_region);
  t.add(
      "  predicted instances %6zu  (kept %llu; too small %llu; label not a thing class %llu; empty after mapping "
      "%zu)\n",
      predictions, (unsigned long long)r.predictions_kept, (unsigned long long)r.predictions_too_small,
      (unsigned long long)r.predictions_bad_label, predictions_empty);
  t.add("  matched GT at IoU>0.5 %4llu\n", (unsigned long long)d.matched_gt);
  t.add("  fragmentation       %6s  (predictions with > half on a matched GT, per matched GT; 1 = none)\n",
        fmt("%6.3f", d.fragmentation).c_str());
  t.add("  merge errors        %6llu  (predictions covering > half of each of >= 2 GT)\n",
        (unsigned long long)d.merge_errors);

  t.add("\n  IoU threshold ");
  for (double x : r.thresholds) t.add(" %5.2f", x);
  t.add("\n  AP            ");
  for (double a : ap_per_threshold(r)) t.add(" %5s", fmt("%5.3f", a).c_str());
  t.add("\n");
}

// The AP numbers shared by both JSON documents.
void add_ap_json(nlohmann::json& j, const ApResult& r, const ClassNames& names) {
  const Diagnostics& d = r.diagnostics;
  j["ap"] = number(r.ap);
  j["ap50"] = number(r.ap50);
  j["ap25"] = number(r.ap25);
  j["thresholds"] = r.thresholds;
  j["ap_per_threshold"] = numbers(ap_per_threshold(r));
  j["predictions_kept"] = r.predictions_kept;
  j["predictions_too_small"] = r.predictions_too_small;
  j["predictions_bad_label"] = r.predictions_bad_label;
  j["matched_gt_50"] = d.matched_gt;
  j["fragments"] = d.fragments;
  j["fragmentation"] = number(d.fragmentation);
  j["merge_errors"] = d.merge_errors;
  nlohmann::json classes = nlohmann::json::array();
  for (const ClassAp& c : r.classes) {
    nlohmann::json cj;
    cj["label"] = c.label;
    cj["name"] = names(c.label);
    cj["ap"] = number(c.ap_mean);
    cj["ap50"] = number(c.ap[kThresholdAp50]);
    cj["ap25"] = number(c.ap[kThresholdAp25]);
    cj["ap_per_threshold"] = numbers(c.ap);
    nlohmann::json counts = nlohmann::json::array();
    for (size_t t = 0; t < c.counts.size(); ++t) {
      const ThresholdCounts& n = c.counts[t];
      counts.push_back({{"threshold", r.thresholds[t]},
                        {"gt", n.gt},
                        {"predictions", n.predictions},
                        {"tp", n.tp},
                        {"fp", n.fp},
                        {"duplicate_fp", n.duplicate_fp},
                        {"ignored", n.ignored},
                        {"hard_fn", n.hard_fn}});
    }
    cj["counts"] = counts;
    classes.push_back(cj);
  }
  j["classes"] = classes;
}

}  // namespace

std::vector<double> ap_per_threshold(const ApResult& r) {
  std::vector<double> out;
  for (size_t t = 0; t < r.thresholds.size(); ++t) {
    double s = 0.0;
    size_t n = 0;
    for (const ClassAp& c : r.classes)
      if (!std::isnan(c.ap[t])) s += c.ap[t], ++n;
    out.push_back(n ? s / double(n) : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

std::string format_report_table(const EvalReport& rep) {
  Table t;
  t.add("esam eval: %s\n  vs %s\n", rep.pred_dir.c_str(), rep.gt_source.c_str());
  t.add("  %s; %s; %s; min region %u vertices\n", rep.class_aware ? "class-aware" : "class-agnostic",
        rep.nearest_neighbour ? ("1-NN mapping " + std::to_string(rep.num_points) + " points -> " +
                                 std::to_string(rep.num_vertices) + " vertices")
                                    .c_str()
                              : ("no mapping (" + std::to_string(rep.num_vertices) + " vertices)").c_str(),
        rep.segment_smoothing ? ("segment smoothing over " + std::to_string(rep.num_segments) + " segments").c_str()
                              : "no segment smoothing",
        rep.min_region_size);
  t.add("  %s\n", order_line(rep.gt_order,
                             rep.model_order ? "in model order" : "in file order (instances.json has no model_order)")
                      .c_str());
  if (rep.class_aware)
    t.add("  labels read as %s\n", rep.labels == LabelMode::class_id ? "class ids" : "thing-class indices");
  for (const std::string& n : rep.notes) t.add("  note: %s\n", n.c_str());
  add_ap_body(t, rep.ap, ClassNames{rep.class_aware, rep.class_names}, rep.gt_instances, rep.gt_instances_small,
              rep.min_region_size, rep.predictions, rep.predictions_empty);
  return t.s;
}

nlohmann::json report_json(const EvalReport& rep) {
  const ApResult& r = rep.ap;
  nlohmann::json j;
  j["pred"] = rep.pred_dir;
  j["gt"] = rep.gt_source;
  j["mode"] = rep.class_aware ? "class-aware" : "class-agnostic";
  if (rep.class_aware) j["labels"] = label_mode_name(rep.labels);
  j["gt_order"] = gt_order_name(rep.gt_order);
  j["prediction_order"] = rep.model_order ? "model" : "file";
  j["nearest_neighbour"] = rep.nearest_neighbour;
  j["segment_smoothing"] = rep.segment_smoothing;
  j["min_region_size"] = rep.min_region_size;
  j["num_points"] = rep.num_points;
  j["num_vertices"] = rep.num_vertices;
  j["num_segments"] = rep.num_segments;
  add_ap_json(j, r, ClassNames{rep.class_aware, rep.class_names});
  j["gt_instances"] = rep.gt_instances;
  j["gt_instances_small"] = rep.gt_instances_small;
  j["predictions"] = rep.predictions;
  j["predictions_empty"] = rep.predictions_empty;
  j["notes"] = rep.notes;
  return j;
}

std::string format_split_table(const SplitReport& rep) {
  Table t;
  const size_t n = rep.scenes.size();
  t.add("esam eval: %zu scene%s of %s\n", n, n == 1 ? "" : "s", rep.pred_root.c_str());
  t.add("  vs %s %s%s\n", rep.gt_layout == "processed" ? "ESAM processed layout" : "synthetic scenes in",
        rep.gt_root.c_str(), rep.label_set.empty() ? "" : (" (" + rep.label_set + " labels)").c_str());
  t.add("  %s; %s; segment smoothing on %zu of %zu scenes; min region %u vertices; AP pooled over all scenes\n",
        rep.class_aware ? "class-aware" : "class-agnostic", rep.nearest_neighbour ? "1-NN mapping" : "no mapping",
        rep.scenes_smoothed, n, rep.min_region_size);
  t.add("  %s\n", order_line(rep.gt_order, rep.scenes_model_order == n
                                               ? "in model order"
                                               : "in model order in " + std::to_string(rep.scenes_model_order) +
                                                     " of " + std::to_string(n) + " runs, file order in the others")
                      .c_str());
  if (rep.class_aware)
    t.add("  labels read as %s\n", rep.labels == LabelMode::class_id ? "class ids" : "thing-class indices");
  for (const std::string& note : rep.notes) t.add("  note: %s\n", note.c_str());

  t.add("\n  %-24s %6s %6s %6s %6s %8s %8s\n", "scene", "GT", "small", "pred", "kept", "match50", "match25");
  uint64_t gt = 0, kept = 0, m50 = 0, m25 = 0;
  for (size_t i = 0; i < n; ++i) {
    const SceneSummary& s = rep.scenes[i];
    const SceneCounts& c = rep.ap.scenes[i];
    t.add("  %-24.24s %6llu %6llu %6zu %6llu %8llu %8llu\n", s.name.c_str(), (unsigned long long)s.gt_instances,
          (unsigned long long)s.gt_instances_small, s.predictions, (unsigned long long)c.predictions_kept,
          (unsigned long long)c.matched[kThresholdAp50], (unsigned long long)c.matched[kThresholdAp25]);
    gt += c.gt, kept += c.predictions_kept, m50 += c.matched[kThresholdAp50], m25 += c.matched[kThresholdAp25];
  }
  t.add("  %-24s %6llu %6llu %6zu %6llu %8llu %8llu\n", "total", (unsigned long long)rep.gt_instances,
        (unsigned long long)rep.gt_instances_small, rep.predictions, (unsigned long long)kept, (unsigned long long)m50,
        (unsigned long long)m25);
  add_ap_body(t, rep.ap, ClassNames{rep.class_aware, rep.class_names}, rep.gt_instances, rep.gt_instances_small,
              rep.min_region_size, rep.predictions, rep.predictions_empty);
  return t.s;
}

nlohmann::json split_report_json(const SplitReport& rep) {
  nlohmann::json j;
  j["pred"] = rep.pred_root;
  j["gt"] = rep.gt_root;
  j["gt_layout"] = rep.gt_layout;
  if (!rep.label_set.empty()) j["label_set"] = rep.label_set;
  j["mode"] = rep.class_aware ? "class-aware" : "class-agnostic";
  if (rep.class_aware) j["labels"] = label_mode_name(rep.labels);
  j["pooled"] = true;
  j["gt_order"] = gt_order_name(rep.gt_order);
  j["nearest_neighbour"] = rep.nearest_neighbour;
  j["min_region_size"] = rep.min_region_size;
  j["num_scenes"] = rep.scenes.size();
  j["scenes_smoothed"] = rep.scenes_smoothed;
  j["scenes_model_order"] = rep.scenes_model_order;
  add_ap_json(j, rep.ap, ClassNames{rep.class_aware, rep.class_names});
  j["gt_instances"] = rep.gt_instances;
  j["gt_instances_small"] = rep.gt_instances_small;
  j["predictions"] = rep.predictions;
  j["predictions_empty"] = rep.predictions_empty;
  nlohmann::json scenes = nlohmann::json::array();
  for (size_t i = 0; i < rep.scenes.size(); ++i) {
    const SceneSummary& s = rep.scenes[i];
    const SceneCounts& c = rep.ap.scenes[i];
    scenes.push_back({{"scene", s.name},
                      {"pred", s.pred_dir},
                      {"gt", s.gt_source},
                      {"num_points", s.num_points},
                      {"num_vertices", s.num_vertices},
                      {"num_segments", s.num_segments},
                      {"segment_smoothing", s.segment_smoothing},
                      {"prediction_order", s.model_order ? "model" : "file"},
                      {"gt_instances", s.gt_instances},
                      {"gt_instances_small", s.gt_instances_small},
                      {"gt_eligible", c.gt},
                      {"predictions", s.predictions},
                      {"predictions_kept", c.predictions_kept},
                      {"predictions_empty", s.predictions_empty},
                      {"matched_50", c.matched[kThresholdAp50]},
                      {"matched_25", c.matched[kThresholdAp25]},
                      {"matched_per_threshold", c.matched},
                      {"notes", s.notes}});
  }
  j["scenes"] = scenes;
  j["notes"] = rep.notes;
  return j;
}

}  // namespace esam::eval
