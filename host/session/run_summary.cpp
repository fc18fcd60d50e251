#include "session/run_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace esam::session {

namespace {

nlohmann::json latency_json(const LatencyStats& st) {
  return {{"frames", st.frames}, {"first", st.first_ms}, {"p50", st.p50_ms},          {"p95", st.p95_ms},
          {"p99", st.p99_ms},    {"max", st.max_ms},     {"max_frame", st.max_index}, {"mean", st.mean_ms}};
}

}  // namespace

std::vector<StageTotal> stage_totals(const std::vector<FrameResult>& frames, bool ahead) {
  std::vector<StageTotal> totals;
  for (const auto& f : frames)
    for (const auto& s : ahead ? f.ahead : f.stages) {
      auto it = std::find_if(totals.begin(), totals.end(), [&](const StageTotal& t) { return t.stage == s.stage; });
      if (it == totals.end()) it = totals.insert(totals.end(), StageTotal{s.stage, 0, 0});
      ++it->calls;
      it->total_ms += s.ms;
    }
  return totals;
}

double nearest_rank(const std::vector<double>& sorted, double q) {
  return sorted[size_t(std::max(1.0, std::ceil(q * double(sorted.size())))) - 1];
}

LatencyStats latency_stats(const std::vector<FrameResult>& frames) {
  LatencyStats st;
  std::vector<double> ms;
  for (const auto& f : frames) {
    if (f.skipped) continue;
    if (ms.empty()) st.first_ms = f.total_ms;
    if (f.total_ms >= st.max_ms) st.max_ms = f.total_ms, st.max_index = f.index;
    ms.push_back(f.total_ms);
  }
  st.frames = ms.size();
  if (ms.empty()) return st;
  double sum = 0;
  for (double v : ms) sum += v;
  st.mean_ms = sum / double(ms.size());
  std::sort(ms.begin(), ms.end());
  st.p50_ms = nearest_rank(ms, 0.50), st.p95_ms = nearest_rank(ms, 0.95), st.p99_ms = nearest_rank(ms, 0.99);
  return st;
}

std::string latency_line(const LatencyStats& st) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "latency over %zu frames: first %.1f ms, p50 %.1f, p95 %.1f, p99 %.1f, max %.1f ms (frame %zu)\n",
                st.frames, st.first_ms, st.p50_ms, st.p95_ms, st.p99_ms, st.max_ms, st.max_index);
  return buf;
}

nlohmann::json memory_samples(const std::vector<FrameResult>& frames) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < frames.size(); ++i) {
    if (i % 100 != 0 && i + 1 != frames.size()) continue;
    const auto& f = frames[i];
    out.push_back({{"frame", f.index},
                   {"host_rss_bytes", f.host_rss_bytes},
                   {"device_bytes", f.device_bytes},
                   {"state_bytes", f.state_bytes},
                   {"map_points", f.map_points},
                   {"stored", f.merge.total}});
  }
  return out;
}

nlohmann::json summary_json(const RunInfo& info, const std::vector<FrameResult>& frames, const OnlineSession& session) {
  size_t skipped = 0;
  nlohmann::json per_frame = nlohmann::json::array();
  for (const auto& f : frames) {
    skipped += f.skipped;
    nlohmann::json ms = nlohmann::json::object();
    for (const auto& s : f.stages) ms[s.stage] = s.ms;
    nlohmann::json j = {{"index", f.index}, {"name", f.name}, {"skipped", f.skipped}};
    nlohmann::json ahead_ms = nlohmann::json::object();
    for (const auto& s : f.ahead) ahead_ms[s.stage] = s.ms;
    if (f.skipped) j["reason"] = f.skip_reason;
    j.update({{"points", f.points},
              {"masks", f.masks},
              {"superpoints", f.superpoints},
              {"instances", f.merge.frame_instances},
              {"matched", f.merge.matched},
              {"added", f.merge.added},
              {"stored", f.merge.total},
              {"map_points", f.map_points},
              {"new_pipelines", f.new_pipelines},
              {"total_ms", f.total_ms},
              {"stage_ms", ms}});
    if (!f.ahead.empty()) j["ahead_ms"] = ahead_ms;
    if (!f.new_pipeline_keys.empty()) j["new_pipeline_keys"] = f.new_pipeline_keys;
    per_frame.push_back(std::move(j));
  }
  auto totals_json = [&](bool ahead) {
    nlohmann::json stages = nlohmann::json::array();
    for (const auto& t : stage_totals(frames, ahead))
      stages.push_back({{"stage", t.stage},
                        {"calls", t.calls},
                        {"total_ms", t.total_ms},
                        {"mean_ms", t.calls ? t.total_ms / double(t.calls) : 0.0}});
    return stages;
  };
  const size_t processed = frames.size() - skipped;
  return {
      {"format", "esam-vk-run-summary"},
      {"version", 1},
      {"input", info.input},
      {"layout", info.layout},
      {"mask_source", info.mask_source},
      {"segmenter", info.segmenter},
      {"merge", info.merge},
      {"device", info.device},
      {"seed", info.seed},
      {"points_per_frame", session.options().frame.num_points},
      {"partial", info.partial},
      {"frames", {{"sequence", info.sequence_frames}, {"processed", processed}, {"skipped", skipped}}},
      {"instances", {{"stored", session.merger().instances().size()}, {"returned", session.merger().view().size()}}},
      {"map_points", session.map().size()},
      {"memory_bytes", {{"map", session.map().memory_bytes()}, {"merger", session.merger().memory_bytes()}}},
      {"memory_per_100_frames", memory_samples(frames)},
      {"wall_s", info.wall_s},
      {"warm_up_ms", info.warm_up_ms},
      {"overlap", info.overlap},
      {"frames_per_s", info.wall_s > 0 ? double(frames.size()) / info.wall_s : 0.0},
      {"latency_ms", latency_json(latency_stats(frames))},
      {"stages", totals_json(false)},
      {"stages_ahead", totals_json(true)},
      {"per_frame", per_frame}};
}

std::string stage_table(const std::vector<FrameResult>& frames) {
  const auto totals = stage_totals(frames);
  double all = 0;
  for (const auto& t : totals) all += t.total_ms;
  std::string out = "stage            calls    total ms     mean ms   share\n";
  char line[160];
  for (const auto& t : totals) {
    std::snprintf(line, sizeof line, "%-15s %6zu %11.1f %11.2f %6.1f %%\n", t.stage.c_str(), t.calls, t.total_ms,
                  t.calls ? t.total_ms / double(t.calls) : 0.0, all > 0 ? 100.0 * t.total_ms / all : 0.0);
    out += line;
  }
  std::snprintf(line, sizeof line, "%-15s %6s %11.1f\n", "all", "", all);
  out += line;
  // Host work that ran on the background thread, overlapped with the previous frame (not in "all").
  for (const auto& t : stage_totals(frames, true)) {
    std::snprintf(line, sizeof line, "%-15s %6zu %11.1f %11.2f   ahead\n", t.stage.c_str(), t.calls, t.total_ms,
                  t.calls ? t.total_ms / double(t.calls) : 0.0);
    out += line;
  }
  return out;
}

}  // namespace esam::session
