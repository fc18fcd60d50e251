#pragma once
// The files of a run directory, written together: points.bin, instance_points.bin, instances.ply,
// render.png, summary.json and, last, instances.json (the index of the others, and the mark that the set
// is complete). All are staged first and renamed at the end, so a failure on the way leaves an earlier
// run's files whole and consistent, and a process killed while renaming leaves no instances.json.
#include <string>
#include <vector>

#include "session/online_session.h"
#include "session/run_summary.h"

namespace esam::session {

// The six files of the run directory `out_dir`, instances.json last.
std::vector<std::string> run_output_paths(const std::string& out_dir);

// Writes the run directory `out_dir` (created if missing); returns the milliseconds it took (also stored
// in summary.json as write_outputs_ms). Throws esam::Error naming the file on a write error.
double write_run_outputs(const std::string& out_dir, const OnlineSession& session, const RunInfo& info,
                         const std::vector<FrameResult>& frames);

}  // namespace esam::session
