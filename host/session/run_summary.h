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
};

struct StageTotal {
  std::string stage;
  size_t calls = 0;
  double total_ms = 0;
};

// Per-stage totals over the frames, in the order the stages first appeared.
std::vector<StageTotal> stage_totals(const std::vector<FrameResult>& frames);

nlohmann::json summary_json(const RunInfo& info, const std::vector<FrameResult>& frames, const OnlineSession& session);

// The per-stage table printed at the end of `esam run`.
std::string stage_table(const std::vector<FrameResult>& frames);

}  // namespace esam::session
