// Profiler: per-label aggregation of GPU dispatch times, a text table and a Chrome-trace writer.
#include "esam/gpu/profiler.h"

#include <algorithm>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "esam/error.h"

namespace esam::gpu {

static constexpr size_t kMaxTraceEvents = 200000;

void Profiler::add(const std::string& label, uint64_t start_ticks, uint64_t end_ticks, double period_ns) {
  if (!have_origin_) {
    origin_ = start_ticks;
    have_origin_ = true;
  }
  const double dur = double(end_ticks - start_ticks) * period_ns * 1e-3;
  Stat& s = stats_[label];
  s.calls++;
  s.total_us += dur;
  if (events_.size() < kMaxTraceEvents)
    events_.push_back({label, double(int64_t(start_ticks - origin_)) * period_ns * 1e-3, dur});
}

std::string Profiler::table() const {
  std::vector<std::pair<std::string, Stat>> rows(stats_.begin(), stats_.end());
  std::sort(rows.begin(), rows.end(), [](auto& a, auto& b) { return a.second.total_us > b.second.total_us; });
  double total = 0;
  for (auto& r : rows) total += r.second.total_us;
  std::string out = "esam profile (GPU time per dispatch label)\n";
  char line[256];
  std::snprintf(line, sizeof line, "%-40s %8s %12s %10s %6s\n", "label", "calls", "total ms", "mean us", "%");
  out += line;
  for (auto& [label, s] : rows) {
    std::snprintf(line, sizeof line, "%-40.40s %8llu %12.3f %10.2f %6.1f\n", label.c_str(), (unsigned long long)s.calls,
                  s.total_us * 1e-3, s.total_us / double(s.calls), total > 0 ? 100.0 * s.total_us / total : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%-40s %8s %12.3f\n", "total", "", total * 1e-3);
  return out + line;
}

void Profiler::write_trace(const std::string& path) const {
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : events_)
    ev.push_back({{"name", e.label},
                  {"ph", "X"},
                  {"ts", e.start_us},
                  {"dur", e.dur_us},
                  {"pid", 1},
                  {"tid", 1},
                  {"cat", "gpu"}});
  std::ofstream f(path);
  if (!f) fail("ESAM_PROFILE_TRACE", "cannot write " + path);
  f << nlohmann::json{{"traceEvents", ev}, {"displayTimeUnit", "ms"}}.dump(1) << "\n";
}

void Profiler::clear() {
  stats_.clear();
  events_.clear();
  have_origin_ = false;
}

}  // namespace esam::gpu
