#pragma once
// summary.json of a run: what ran (input, layout, masks, segmenter, merging rule, device), the per-frame
// results and stage times, the per-stage totals, counts and the memory of the map and merger state.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "session/online_session.h"

namespace esam::session {

struct RunInfo {
  std::string input, layout, mask_source, segmenter, merge, device;
  uint64_t seed = 0;
  size_t sequence_frames = 0;  // frames of the recording after --every / --max-frames
  double wall_s = 0;
  double warm_up_ms = 0;  // the network's warm-up before the first frame (0: none)
  bool overlap = false;   // frame t+1 prepared on a background thread while frame t was pushed
  bool partial = false;   // stopped on request (Ctrl-C) before the last frame
};

struct StageTotal {
  std::string stage;
  size_t calls = 0;
  double total_ms = 0;
};

// Per-frame latency of the processed (not skipped) frames: the first frame apart (it pays the pipeline
// compilation), and the nearest-rank percentiles of all of them.
struct LatencyStats {
  size_t frames = 0;
  double first_ms = 0, p50_ms = 0, p95_ms = 0, p99_ms = 0, max_ms = 0, mean_ms = 0;
  size_t max_index = 0;  // stream position of the slowest frame
};
LatencyStats latency_stats(const std::vector<FrameResult>& frames);

// Nearest-rank percentile of ascending `sorted` (not empty): the smallest value with at least q of the values
// at or below it.
double nearest_rank(const std::vector<double>& sorted, double q);

// "latency: first 2403 ms, p50 … ms, p95 …, p99 …, max … (frame 17)" for the end-of-run table.
std::string latency_line(const LatencyStats& stats);

// Per-stage totals over the frames, in the order the stages first appeared: of the stages on the pushing
// thread, or (ahead) of the host work that ran ahead on the background thread.
std::vector<StageTotal> stage_totals(const std::vector<FrameResult>& frames, bool ahead = false);

// Memory at every 100th frame (stream position 0, 100, 200, …) and at the last: host RSS, device bytes,
// the map's and merger's bytes, map points and stored instances.
nlohmann::json memory_samples(const std::vector<FrameResult>& frames);

nlohmann::json summary_json(const RunInfo& info, const std::vector<FrameResult>& frames, const OnlineSession& session);

// The per-stage table printed at the end of `esam run`.
std::string stage_table(const std::vector<FrameResult>& frames);

}  // namespace esam::session
