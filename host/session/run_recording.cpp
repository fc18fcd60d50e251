#include "session/run_recording.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

#include <unistd.h>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "io/sequence.h"
#include "output/atomic_file.h"
#include "session/frame_dump.h"
#include "session/interrupt.h"
#include "session/online_session.h"
#include "session/progress.h"
#include "session/run_outputs.h"
#include "session/run_summary.h"
#include "session/recording_stream.h"

namespace esam::session {

io::Intrinsics parse_intrinsics(const std::string& text) {
  std::stringstream ss(text);
  std::string tok;
  std::vector<double> v;
  while (std::getline(ss, tok, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(tok, &used));
      if (used != tok.size()) throw std::invalid_argument(tok);
    } catch (const std::exception&) {
      fail("--intrinsics", "'" + text + "' is not fx,fy,cx,cy (four numbers)");
    }
  }
  require(v.size() == 4, "--intrinsics", "'" + text + "' is not fx,fy,cx,cy (four numbers)");
  for (double x : v) require(std::isfinite(x), "--intrinsics", "values must be finite");
  require(v[0] > 0 && v[1] > 0, "--intrinsics", "focal lengths must be positive");
  return {v[0], v[1], v[2], v[3]};
}

double default_max_state_gib() {
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  return pages > 0 && page > 0 ? 0.5 * double(pages) * double(page) / double(1ull << 30) : 8.0;
}

namespace {

std::string frame_line(const FrameResult& r) {
  char buf[256];
  if (r.skipped) {
    std::snprintf(buf, sizeof buf, "%s: skipped (%s)", r.name.c_str(), r.skip_reason.c_str());
    return buf;
  }
  std::snprintf(buf, sizeof buf,
                "%s: %zu points, %zu masks, %zu superpoints, %zu instances (%zu matched, %zu new), %zu stored, %.0f ms",
                r.name.c_str(), r.points, r.masks, r.superpoints, r.merge.frame_instances, r.merge.matched,
                r.merge.added, r.merge.total, r.total_ms);
  return buf;
}

}  // namespace

int run_recording(const RunOptions& o, size_t* frames_run) {
  const auto t0 = std::chrono::steady_clock::now();
  require(!o.out_dir.empty(), "esam run", "--out DIR is required");
  require(std::isfinite(o.max_state_gib) && o.max_state_gib >= 0, "--max-state-gib",
          "must be a positive number of GiB");
  const double max_state_gib = o.max_state_gib > 0 ? o.max_state_gib : default_max_state_gib();
  InterruptGuard interrupt;
  RecordingStream stream(o);
  const io::Sequence& seq = stream.sequence();
  const SequenceFeeder& feeder = stream.feeder();
  OnlineSession& session = stream.session();
  const double warm_up_ms = stream.warm_up_ms();
  if (warm_up_ms > 0)
    std::fprintf(stderr, "esam run: network warmed up in %.0f ms (pipelines built before the first frame)\n",
                 warm_up_ms);
  output::ensure_directory(o.out_dir);
  output::remove_stale_temporaries(run_output_paths(o.out_dir));
  if (!o.dump_dir.empty()) output::ensure_directory(o.dump_dir);
  std::fprintf(stderr, "esam run: %s (%s layout, %zu frames), masks: %s, segmenter: %s\n", seq.dir.c_str(),
               seq.format.c_str(), feeder.size(), feeder.mask_source_name().c_str(),
               session.segmenter().name().c_str());

  std::vector<FrameResult> results;
  Progress progress(feeder.size());
  std::string last_notice;
  std::string stopped;  // why the run ended before its last frame (other than Ctrl-C)
  for (size_t i = 0; i < feeder.size() && !InterruptGuard::requested() && stopped.empty(); ++i) {
    FrameResult r = stream.push(i);
    if (r.skipped) progress.message("esam run: warning: frame " + r.name + " skipped: " + r.skip_reason);
    // Notices (e.g. colour resized to the depth's size) are said once per kind, not for every frame.
    const std::string& notice = feeder.last_frame().notice;
    if (!notice.empty() && notice != last_notice) progress.message("esam run: frame " + r.name + ": " + notice);
    if (!notice.empty()) last_notice = notice;
    if (!o.dump_dir.empty()) dump_frame(o.dump_dir, feeder.last_frame(), session.last_instances());
    progress.update(i + 1, frame_line(r));
    results.push_back(std::move(r));
    const double state_gib = double(session.memory_bytes()) / double(1ull << 30);
    if (state_gib > max_state_gib && i + 1 < feeder.size()) {
      char buf[320];
      std::snprintf(
          buf, sizeof buf,
          "the scene's state (map and instances) reached %.3g GiB after frame %zu of %zu, more "
          "than --max-state-gib %.3g; the frames so far are written as a partial result. Run the recording in "
          "parts (--max-frames, or a split) or raise --max-state-gib",
          state_gib, i + 1, feeder.size(), max_state_gib);
      stopped = buf;
    }
  }
  progress.finish();
  const bool partial = results.size() < feeder.size();
  if (partial && session.frames_merged() == 0 && stopped.empty()) {
    std::fprintf(stderr, "esam run: interrupted before any frame was merged: nothing written to %s\n",
                 o.out_dir.c_str());
    return InterruptGuard::exit_code();
  }
  if (session.frames_merged() == 0)
    fail(seq.dir,
         "no frame could be processed: all " + std::to_string(results.size()) +
             " frames were skipped (first: " + (results.empty() ? std::string("none") : results[0].skip_reason) + ")");

  RunInfo info = stream.info();
  info.partial = partial;
  info.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double write_ms = write_run_outputs(o.out_dir, session, info, results);

  if (frames_run) *frames_run = results.size();
  std::fprintf(stderr, "\n%s", stage_table(results).c_str());
  std::fprintf(stderr, "%s", latency_line(latency_stats(results)).c_str());
  std::fprintf(stderr, "writing outputs  %.1f ms\n", write_ms);
  std::fprintf(
      stderr,
      "esam run: %zu of %zu frames merged, %zu instances stored, %zu returned, %zu map points, state %.1f MiB; wrote "
      "%s/{points.bin, instance_points.bin, instances.json, instances.ply, render.png, summary.json}\n",
      session.frames_merged(), results.size(), session.merger().instances().size(), session.merger().view().size(),
      session.map().size(), double(session.memory_bytes()) / (1 << 20), o.out_dir.c_str());
  if (!stopped.empty()) fail(o.out_dir, stopped);
  if (InterruptGuard::requested()) {
    std::fprintf(
        stderr, "esam run: interrupted: %s\n",
        partial ? ("stopped after frame " + std::to_string(results.size()) + " of " + std::to_string(feeder.size()) +
                   "; the result in " + o.out_dir + " is partial (summary.json \"partial\": true)")
                      .c_str()
                : "the run had finished; its result is complete");
    return InterruptGuard::exit_code();
  }
  return 0;
}

}  // namespace esam::session
