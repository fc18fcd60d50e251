#pragma once
// The `esam eval` outputs: a text table and a JSON document carrying the same numbers plus the
// per-threshold APs and counts.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "eval/evaluate_run.h"

namespace esam::eval {

// AP at each threshold of iou_thresholds(), NaN-aware mean over the classes (as the averages are).
std::vector<double> ap_per_threshold(const ApResult& r);

std::string format_report_table(const EvalReport& rep);

// NaN (a class without GT) is written as null.
nlohmann::json report_json(const EvalReport& rep);

}  // namespace esam::eval
