#pragma once
// The `esam eval` outputs: a text table and a JSON document carrying the same numbers plus the
// per-threshold APs and counts — for one run against one scene, and for a split pooled over scenes
// (with a short per-scene table and per-scene counts).
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/evaluate_run.h"
#include "eval/evaluate_split.h"

namespace esam::eval {

// AP at each threshold of iou_thresholds(), NaN-aware mean over the classes (as the averages are).
std::vector<double> ap_per_threshold(const ApResult& r);

std::string format_report_table(const EvalReport& rep);

// NaN (a class without GT) is written as null.
nlohmann::json report_json(const EvalReport& rep);

// The split: header, per-scene table (GT instances, small ones, predictions, kept, matched at 0.5 and
// 0.25), then the pooled numbers as in format_report_table.
std::string format_split_table(const SplitReport& rep);

// As report_json for the pooled numbers, plus "scenes": one object per scene with its counts.
nlohmann::json split_report_json(const SplitReport& rep);

}  // namespace esam::eval
