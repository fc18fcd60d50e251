// esam bench stream: a recording through the whole online session as `esam run` runs it (2D masks,
// superpoints, network, merge, after the warm-up), in rounds of two orders — each frame prepared when its
// turn comes (the baseline) and frame t+1 prepared on a second thread while frame t is on the device —
// reporting per-frame latency (first frame apart, p50 / p95 / p99 / max), frames per second, the sum of
// the per-stage times beside the measured frame time, and the slowest frames with their stage breakdown.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/bench_cases.h"
#include "esam/error.h"
#include "session/recording_stream.h"
#include "session/run_summary.h"

namespace esam::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct StreamRound {
  std::string order;  // "in order" or "overlapped"
  std::vector<session::FrameResult> frames;
  std::vector<double> wall_ms;  // each push measured around the call (what the caller waits)
  double loop_s = 0;            // the frames' loop, set-up and warm-up excluded
  double warm_up_ms = 0;
};

StreamRound stream_once(gpu::Context& ctx, const session::RunOptions& run, bool overlap) {
  session::RunOptions o = run;
  o.overlap = overlap;
  session::RecordingStream stream(o, &ctx);
  StreamRound r;
  r.order = overlap ? "overlapped" : "in order";
  r.warm_up_ms = stream.warm_up_ms();
  const auto t0 = Clock::now();
  for (size_t i = 0; i < stream.size(); ++i) {
    const auto f0 = Clock::now();
    session::FrameResult f = stream.push(i);
    r.wall_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - f0).count());
    r.frames.push_back(std::move(f));
  }
  r.loop_s = std::chrono::duration<double>(Clock::now() - t0).count();
  require(stream.session().frames_merged() > 0, "bench stream", run.input + ": every frame was skipped");
  return r;
}

nlohmann::json round_json(const StreamRound& r) {
  const session::LatencyStats st = session::latency_stats(r.frames);
  std::vector<double> wall = r.wall_ms;
  std::sort(wall.begin(), wall.end());
  double stage_sum = 0, wall_sum = 0;
  for (size_t i = 0; i < r.frames.size(); ++i) stage_sum += r.frames[i].total_ms, wall_sum += r.wall_ms[i];
  const double n = double(r.frames.size());
  nlohmann::json stages = nlohmann::json::object(), ahead = nlohmann::json::object();
  for (const auto& t : session::stage_totals(r.frames)) stages[t.stage] = t.total_ms / double(t.calls);
  for (const auto& t : session::stage_totals(r.frames, true)) ahead[t.stage] = t.total_ms / double(t.calls);
  return {
      {"order", r.order},
      {"frames", r.frames.size()},
      {"warm_up_ms", r.warm_up_ms},
      {"frames_per_s", r.loop_s > 0 ? n / r.loop_s : 0.0},
      {"latency_ms",
       {{"first", st.first_ms},
        {"p50", st.p50_ms},
        {"p95", st.p95_ms},
        {"p99", st.p99_ms},
        {"max", st.max_ms},
        {"max_frame", st.max_index},
        {"mean", st.mean_ms}}},
      {"wall_ms",
       {{"p50", session::nearest_rank(wall, 0.5)}, {"p99", session::nearest_rank(wall, 0.99)}, {"mean", wall_sum / n}}},
      {"stage_sum_mean_ms", stage_sum / n},
      {"stage_mean_ms", stages},
      {"ahead_mean_ms", ahead},
      {"p99_over_p50", st.p50_ms > 0 ? st.p99_ms / st.p50_ms : 0.0},
      {"first_over_p50", st.p50_ms > 0 ? st.first_ms / st.p50_ms : 0.0}};
}

void print_round(const StreamRound& r, const nlohmann::json& j) {
  const auto& l = j["latency_ms"];
  std::printf(
      "  %-10s first %7.1f  p50 %7.1f  p95 %7.1f  p99 %7.1f  max %7.1f ms (frame %zu)  %5.2f frames/s  "
      "p99/p50 %.2f  first/p50 %.2f\n",
      r.order.c_str(), l["first"].get<double>(), l["p50"].get<double>(), l["p95"].get<double>(), l["p99"].get<double>(),
      l["max"].get<double>(), l["max_frame"].get<size_t>(), j["frames_per_s"].get<double>(),
      j["p99_over_p50"].get<double>(), j["first_over_p50"].get<double>());
  std::printf("  %-10s measured per push: p50 %.1f, mean %.1f ms; sum of its stages: mean %.1f ms\n", "",
              j["wall_ms"]["p50"].get<double>(), j["wall_ms"]["mean"].get<double>(),
              j["stage_sum_mean_ms"].get<double>());
}

// The `count` slowest processed frames of a round, slowest first, with their stages.
nlohmann::json slowest_frames(const StreamRound& r, size_t count) {
  std::vector<size_t> order;
  for (size_t i = 0; i < r.frames.size(); ++i)
    if (!r.frames[i].skipped) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return r.frames[a].total_ms > r.frames[b].total_ms; });
  order.resize(std::min(order.size(), count));
  nlohmann::json out = nlohmann::json::array();
  for (size_t i : order) {
    const auto& f = r.frames[i];
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& s : f.stages) stages[s.stage] = s.ms;
    out.push_back({{"frame", f.index},
                   {"name", f.name},
                   {"total_ms", f.total_ms},
                   {"new_pipelines", f.new_pipelines},
                   {"points", f.points},
                   {"superpoints", f.superpoints},
                   {"stage_ms", stages}});
  }
  return out;
}

}  // namespace

nlohmann::json bench_stream(gpu::Context& ctx, const BenchOptions& o) {
  std::string dir = std::string(ESAM_SOURCE_DIR) + "/../shared/data/livingroom1-micro";
  if (!o.frames_dir.empty()) dir = o.frames_dir;
  require(std::filesystem::exists(dir), "bench stream", dir + " not found: pass --frames RECORDING");
  session::RunOptions run;
  run.input = dir;
  run.weights = o.weights_path;
  run.masks = o.masks;
  run.sam_weights = o.sam_weights;
  run.max_frames = o.quick ? std::min<size_t>(o.stream_frames, 3) : o.stream_frames;
  run.points = o.quick ? std::min(o.points, 4000) : size_t(o.points);
  const int rounds = o.quick ? 1 : o.rounds;

  std::printf(
      "\nstream: %s, %zu frames, %zu points, masks %s, %s; %d round%s of (in order, overlapped), the last "
      "reported\n",
      dir.c_str(), run.max_frames, run.points, o.masks.c_str(),
      o.weights_path.empty() ? "geometric baseline (no --weights)" : ("weights " + o.weights_path).c_str(), rounds,
      rounds == 1 ? "" : "s");
  nlohmann::json all = nlohmann::json::array();
  StreamRound in_order, overlapped;
  for (int k = 0; k < rounds; ++k) {
    std::printf(" round %d\n", k + 1);
    for (bool overlap : {false, true}) {
      StreamRound r = stream_once(ctx, run, overlap);
      nlohmann::json j = round_json(r);
      j["round"] = k + 1;
      print_round(r, j);
      all.push_back(j);
      (overlap ? overlapped : in_order) = std::move(r);
    }
  }
  const nlohmann::json a = round_json(in_order), b = round_json(overlapped);
  const double speedup =
      a["frames_per_s"].get<double>() > 0 ? b["frames_per_s"].get<double>() / a["frames_per_s"].get<double>() : 0;
  std::printf(" overlapped / in order: %.3fx frames per second, p50 %.3fx\n", speedup,
              b["latency_ms"]["p50"].get<double>() > 0
                  ? a["latency_ms"]["p50"].get<double>() / b["latency_ms"]["p50"].get<double>()
                  : 0.0);

  std::printf(" stage means of the last overlapped round (ms):");
  for (const auto& [stage, ms] : b["stage_mean_ms"].items()) std::printf("  %s %.1f", stage.c_str(), ms.get<double>());
  std::printf("\n   ran ahead on the second thread:");
  for (const auto& [stage, ms] : b["ahead_mean_ms"].items()) std::printf("  %s %.1f", stage.c_str(), ms.get<double>());
  const nlohmann::json slow = slowest_frames(overlapped, 3);
  std::printf("\n slowest frames of the last overlapped round:\n");
  for (const auto& f : slow) {
    std::printf("  frame %s: %.1f ms, %zu new pipelines:", f["name"].get<std::string>().c_str(),
                f["total_ms"].get<double>(), f["new_pipelines"].get<size_t>());
    for (const auto& [stage, ms] : f["stage_ms"].items()) std::printf("  %s %.1f", stage.c_str(), ms.get<double>());
    std::printf("\n");
  }
  return {{"recording", dir},
          {"frames", run.max_frames},
          {"points", run.points},
          {"masks", o.masks},
          {"weights", o.weights_path},
          {"rounds", all},
          {"in_order", a},
          {"overlapped", b},
          {"overlap_speedup_fps", speedup},
          {"slowest_overlapped", slow},
          {"slowest_in_order", slowest_frames(in_order, 3)}};
}

}  // namespace esam::cli
