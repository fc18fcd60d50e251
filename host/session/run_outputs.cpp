#include "session/run_outputs.h"

#include <chrono>

#include "output/atomic_file.h"
#include "output/ply_writer.h"
#include "output/render.h"
#include "output/run_files.h"

namespace esam::session {

std::vector<std::string> run_output_paths(const std::string& out_dir) {
  std::vector<std::string> paths;
  for (const char* f :
       {"points.bin", "instance_points.bin", "instances.ply", "render.png", "summary.json", "instances.json"})
    paths.push_back(out_dir + "/" + f);
  return paths;
}

double write_run_outputs(const std::string& out_dir, const OnlineSession& session, const RunInfo& info,
                         const std::vector<FrameResult>& frames) {
  const auto t0 = std::chrono::steady_clock::now();
  output::ensure_directory(out_dir);
  const output::Scene scene = session.scene();
  output::FileBatch batch;
  const auto inst_files = output::instances_bytes(scene);
  const std::vector<std::string> paths = run_output_paths(out_dir);
  batch.stage(paths[0], output::points_bytes(scene));
  batch.stage(paths[1], inst_files.instance_points_bin);
  batch.stage(paths[2], output::ply_bytes(scene));
  const auto png = output::render_png(scene);
  batch.stage(paths[3], std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  const double write_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json summary = summary_json(info, frames, session);
  summary["write_outputs_ms"] = write_ms;
  batch.stage(paths[4], summary.dump(1) + "\n");
  batch.stage(paths[5], inst_files.instances_json);
  batch.commit();
  return write_ms;
}

}  // namespace esam::session
