// Table and JSON of an evaluation (see report.h).
#include "eval/report.h"

#include <cmath>
#include <cstdio>
#include <limits>

namespace esam::eval {
namespace {

std::string fmt(const char* f, double x) {
  if (std::isnan(x)) return "   -  ";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, x);
  return buf;
}

std::string class_name(const EvalReport& rep, int32_t label) {
  if (!rep.class_aware) return "object";
  auto it = rep.class_names.find(label);
  return it != rep.class_names.end() ? it->second : "class " + std::to_string(label);
}

// JSON numbers: NaN becomes null explicitly (not left to the library's default).
nlohmann::json number(double x) { return std::isnan(x) ? nlohmann::json(nullptr) : nlohmann::json(x); }

nlohmann::json numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(number(x));
  return a;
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
  const ApResult& r = rep.ap;
  const Diagnostics& d = r.diagnostics;
  std::string s;
  char line[512];
  auto add = [&](const char* f, auto... a) {
    std::snprintf(line, sizeof line, f, a...);
    s += line;
  };
  add("esam eval: %s\n  vs %s\n", rep.pred_dir.c_str(), rep.gt_source.c_str());
  add("  %s; %s; %s; min region %u vertices\n", rep.class_aware ? "class-aware" : "class-agnostic",
      rep.nearest_neighbour ? ("1-NN mapping " + std::to_string(rep.num_points) + " points -> " +
                               std::to_string(rep.num_vertices) + " vertices").c_str()
                            : ("no mapping (" + std::to_string(rep.num_vertices) + " vertices)").c_str(),
      rep.segment_smoothing ? ("segment smoothing over " + std::to_string(rep.num_segments) + " segments").c_str()
                            : "no segment smoothing",
      rep.min_region_size);
  for (const std::string& n : rep.notes) add("  note: %s\n", n.c_str());
  add("\n  %-22s %7s %7s %7s\n", "", "AP", "AP50", "AP25");
  add("  %-22s %7s %7s %7s\n", "all", fmt("%7.4f", r.ap).c_str(), fmt("%7.4f", r.ap50).c_str(), fmt("%7.4f", r.ap25).c_str());
  if (rep.class_aware) {
    for (const ClassAp& c : r.classes) {
      const ThresholdCounts& n = c.counts[kThresholdAp50];
      if (n.gt == 0 && n.predictions == 0) continue;  // a class absent from this scene and from the predictions
      const std::string name = std::to_string(c.label) + " " + class_name(rep, c.label);
      add("  %-22.22s %7s %7s %7s   GT %llu, predictions %llu\n", name.c_str(), fmt("%7.4f", c.ap_mean).c_str(),
          fmt("%7.4f", c.ap[kThresholdAp50]).c_str(), fmt("%7.4f", c.ap[kThresholdAp25]).c_str(),
          (unsigned long long)n.gt, (unsigned long long)n.predictions);
    }
  }
  add("\n  GT instances        %6llu  (%llu below %u vertices, excluded)\n", (unsigned long long)rep.gt_instances,
      (unsigned long long)rep.gt_instances_small, rep.min_region_size);
  add("  predicted instances %6zu  (kept %llu; too small %llu; label not a thing class %llu; empty after mapping %zu)\n",
      rep.predictions, (unsigned long long)r.predictions_kept, (unsigned long long)r.predictions_too_small,
      (unsigned long long)r.predictions_bad_label, rep.predictions_empty);
  add("  matched GT at IoU>0.5 %4llu\n", (unsigned long long)d.matched_gt);
  add("  fragmentation       %6s  (predictions with > half on a matched GT, per matched GT; 1 = none)\n",
      fmt("%6.3f", d.fragmentation).c_str());
  add("  merge errors        %6llu  (predictions covering > half of each of >= 2 GT)\n", (unsigned long long)d.merge_errors);

  add("\n  IoU threshold ");
  for (double t : r.thresholds) add(" %5.2f", t);
  add("\n  AP            ");
  for (double a : ap_per_threshold(r)) add(" %5s", fmt("%5.3f", a).c_str());
  add("\n");
  return s;
}

nlohmann::json report_json(const EvalReport& rep) {
  const ApResult& r = rep.ap;
  const Diagnostics& d = r.diagnostics;
  nlohmann::json j;
  j["pred"] = rep.pred_dir;
  j["gt"] = rep.gt_source;
  j["mode"] = rep.class_aware ? "class-aware" : "class-agnostic";
  j["nearest_neighbour"] = rep.nearest_neighbour;
  j["segment_smoothing"] = rep.segment_smoothing;
  j["min_region_size"] = rep.min_region_size;
  j["num_points"] = rep.num_points;
  j["num_vertices"] = rep.num_vertices;
  j["num_segments"] = rep.num_segments;
  j["ap"] = number(r.ap);
  j["ap50"] = number(r.ap50);
  j["ap25"] = number(r.ap25);
  j["thresholds"] = r.thresholds;
  j["ap_per_threshold"] = numbers(ap_per_threshold(r));
  j["gt_instances"] = rep.gt_instances;
  j["gt_instances_small"] = rep.gt_instances_small;
  j["predictions"] = rep.predictions;
  j["predictions_kept"] = r.predictions_kept;
  j["predictions_too_small"] = r.predictions_too_small;
  j["predictions_bad_label"] = r.predictions_bad_label;
  j["predictions_empty"] = rep.predictions_empty;
  j["matched_gt_50"] = d.matched_gt;
  j["fragments"] = d.fragments;
  j["fragmentation"] = number(d.fragmentation);
  j["merge_errors"] = d.merge_errors;
  nlohmann::json classes = nlohmann::json::array();
  for (const ClassAp& c : r.classes) {
    nlohmann::json cj;
    cj["label"] = c.label;
    cj["name"] = class_name(rep, c.label);
    cj["ap"] = number(c.ap_mean);
    cj["ap50"] = number(c.ap[kThresholdAp50]);
    cj["ap25"] = number(c.ap[kThresholdAp25]);
    cj["ap_per_threshold"] = numbers(c.ap);
    nlohmann::json counts = nlohmann::json::array();
    for (size_t t = 0; t < c.counts.size(); ++t) {
      const ThresholdCounts& n = c.counts[t];
      counts.push_back({{"threshold", r.thresholds[t]}, {"gt", n.gt}, {"predictions", n.predictions}, {"tp", n.tp},
                        {"fp", n.fp}, {"duplicate_fp", n.duplicate_fp}, {"ignored", n.ignored}, {"hard_fn", n.hard_fn}});
    }
    cj["counts"] = counts;
    classes.push_back(cj);
  }
  j["classes"] = classes;
  j["notes"] = rep.notes;
  return j;
}

}  // namespace esam::eval
