#pragma once
// GPU timestamps per dispatch, aggregated by label. ESAM_PROFILE=1 prints a table (calls/total/mean) when
// the context is destroyed; ESAM_PROFILE_TRACE=FILE also writes a Chrome-trace JSON (chrome://tracing,
// Perfetto).
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace esam::gpu {

struct TimedEvent {
  std::string label;
  double start_us = 0, dur_us = 0;  // GPU clock, relative to the profiler's first event
};

class Profiler {
 public:
  struct Stat {
    uint64_t calls = 0;
    double total_us = 0;
  };
  bool enabled = false;
  std::string trace_path;

  void add(const std::string& label, uint64_t start_ticks, uint64_t end_ticks, double period_ns);
  const std::map<std::string, Stat>& stats() const { return stats_; }
  std::string table() const;
  void write_trace(const std::string& path) const;
  void clear();

 private:
  std::map<std::string, Stat> stats_;
  std::vector<TimedEvent> events_;
  bool have_origin_ = false;
  uint64_t origin_ = 0;
};

}  // namespace esam::gpu
