// esam bench model: one online frame of a real recording through the whole network (backbone to merge
// head), per stage, with the FLOPs of each stage, the effective GFLOP/s, peak device memory, and the
// same frames through the PyTorch reference on the CPU in the same run as the baseline.
//
// Frames: ../shared/data/livingroom1-micro frames 0 and 1 (built-in segmenter masks → superpoints,
// N sampled points). Frame 0 fills the adapters' memory; frame 1 — a frame with memory, as every frame
// after the first of a scene — is the one timed.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "cli/bench_cases.h"
#include "esam/error.h"
#include "model/flops.h"
#include "model/frame_npy.h"
#include "esam/model/model.h"
#include "model/npy.h"
#include "io/sequence.h"
#include "pipeline/frame_input.h"
#include "pipeline/segmenter.h"

#ifndef ESAM_SOURCE_DIR
#define ESAM_SOURCE_DIR "."
#endif

namespace esam::cli {

namespace {

std::vector<model::FrameInput> bench_frames(const BenchOptions& o, const model::ModelConfig& cfg) {
  std::string dir = std::string(ESAM_SOURCE_DIR) + "/../shared/data/livingroom1-micro";
  if (!o.frames_dir.empty()) dir = o.frames_dir;
  io::Sequence seq = io::open_sequence(dir);
  require(seq.frames.size() >= 2, "bench model", dir + " needs at least two frames");
  pipeline::SegmenterSource masks;
  pipeline::FrameOptions fo;
  fo.num_points = size_t(o.points);
  fo.superpoints.kmeans_clusters = cfg.kmeans_clusters;
  std::vector<model::FrameInput> frames;
  for (size_t i = 0; i < 2; ++i) {
    pipeline::PreparedFrame f = pipeline::prepare_sequence_frame(seq, i, masks, fo);
    require(!f.skipped, "bench model", "frame " + std::to_string(i) + " of " + dir + " was skipped: " + f.skip_reason);
    frames.push_back(std::move(f.input));
  }
  return frames;
}

// Runs tools/reference/bench_reference.py on the same frames (Debian PyTorch under /usr/bin/python3).
nlohmann::json reference_baseline(const BenchOptions& o, const std::vector<model::FrameInput>& frames) {
  require(frames.size() >= 2, "bench model", "needs two frames");
  const std::string tool = std::string(ESAM_SOURCE_DIR) + "/tools/reference/bench_reference.py";
  if (!std::filesystem::exists(tool) || !std::filesystem::exists("/usr/bin/python3"))
    return {{"error", "reference not found"}};
  auto tmp = std::filesystem::temp_directory_path() / ("esam_bench_model_" + std::to_string(::getpid()));
  std::filesystem::create_directories(tmp);
  // The reference times one frame on its own (its adapters in first-frame mode): the timed frame 1.
  model::write_frame_input(tmp.string(), frames[1]);
  const std::string fp = (tmp / "input_points.npy").string(), sp = (tmp / "input_superpoints.npy").string();
  std::string out = (tmp / "ref.json").string();
  std::string cmd = "/usr/bin/python3 '" + tool + "' --weights '" + o.weights_path + "' --frame '" + fp +
                    "' --superpoints '" + sp + "' --reps " + std::to_string(std::max(1, o.reps));
  cmd += " --json '" + out + "'";
  std::printf("running the PyTorch reference on the CPU (this takes a while) ...\n");
  std::fflush(stdout);
  nlohmann::json j = run_json_tool(cmd, out, (tmp / "ref.log").string(), "bench_reference.py");
  std::filesystem::remove_all(tmp);
  return j;
}

}  // namespace

nlohmann::json bench_model(gpu::Context& ctx, const BenchOptions& o) {
  require(!o.weights_path.empty(), "bench model",
          "needs --weights FILE (e.g. tools/make_random_weights.py --preset esam-e W.safetensors)");
  model::Weights w = model::Weights::load(o.weights_path);
  const model::ModelConfig cfg = w.config();
  std::vector<model::FrameInput> frames = bench_frames(o, cfg);
  model::Model net(ctx, std::move(w));
  net.set_count_flops(true);
  std::printf("\nmodel: %s (%s), %zu points, %d / %d superpoints\n", o.weights_path.c_str(), cfg.variant.c_str(),
              frames[1].num_points(), frames[0].num_superpoints, frames[1].num_superpoints);

  model::StageTimes best;
  double best_total = 1e300;
  size_t kept = 0;
  for (int r = 0; r < std::max(1, o.reps) + 1; ++r) {  // the first repetition also compiles the pipelines
    net.reset();
    net.forward(frames[0]);
    auto inst = net.forward(frames[1]);
    kept = inst.size();
    if (r > 0 && net.last_times().total() < best_total) {
      best_total = net.last_times().total();
      best = net.last_times();
    }
  }
  model::FrameFlops fl = model::frame_flops(cfg, net.last_stats());
  double stage_ms[7] = {best.upload,  best.voxelize, best.backbone,   best.adapters,
                        best.pooling, best.decoder,  best.postprocess};
  double stage_gf[7] = {0, 0, fl.backbone, fl.adapters, fl.pooling, fl.decoder, fl.postprocess};
  nlohmann::json stages = nlohmann::json::array();
  std::printf("%-12s %10s %10s %10s\n", "stage", "ms", "GFLOP", "GFLOP/s");
  for (int s = 0; s < 7; ++s) {
    double gf = stage_gf[s] * 1e-9;
    std::printf("%-12s %10.1f %10.2f %10.1f\n", model::kStageNames[size_t(s)], stage_ms[s], gf,
                stage_ms[s] > 0 ? gf / (stage_ms[s] * 1e-3) : 0.0);
    stages.push_back({{"stage", model::kStageNames[size_t(s)]}, {"ms", stage_ms[s]}, {"gflop", gf}});
  }
  double total_gf = fl.total() * 1e-9;
  std::printf("%-12s %10.1f %10.2f %10.1f   (%zu instances kept; peak device memory %.1f MiB)\n", "total", best_total,
              total_gf, total_gf / (best_total * 1e-3), kept, double(net.device_bytes_peak()) / (1 << 20));
  nlohmann::json out = {{"weights", o.weights_path},
                        {"variant", cfg.variant},
                        {"points", frames[1].num_points()},
                        {"superpoints", frames[1].num_superpoints},
                        {"stages", stages},
                        {"total_ms", best_total},
                        {"total_gflop", total_gf},
                        {"instances", kept},
                        {"peak_device_bytes", net.device_bytes_peak()}};
  if (!o.dump_dir.empty()) {
    // The same two frames once more with stage dumps on (untimed), beside their inputs, so that
    // tools/reference/run_reference.py can run them and compare_dumps.py compare every stage.
    model::ModelOptions mo;
    mo.dump_dir = o.dump_dir;
    model::Model dumper(ctx, model::Weights::load(o.weights_path), mo);
    for (size_t i = 0; i < frames.size(); ++i) {
      model::FrameInput f = frames[i];
      f.frame_index = i;
      dumper.forward(f);
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%04zu", i);
      model::write_frame_input(o.dump_dir + name, f);
    }
    std::printf("wrote the stage dumps of both frames to %s\n", o.dump_dir.c_str());
  }
  if (!o.quick && !o.no_reference) {
    nlohmann::json ref = reference_baseline(o, frames);
    out["reference"] = ref;
    if (ref.contains("total_ms_best")) {
      double rt = ref["total_ms_best"].get<double>();
      std::printf("PyTorch reference on the CPU (%s): %.1f ms for the same frame -> ESAM-VK is %.2fx faster\n",
                  ref.value("blas", std::string("?")).c_str(), rt, rt / best_total);
      out["speedup_vs_reference"] = rt / best_total;
    } else {
      std::printf("PyTorch reference baseline unavailable: %s\n", ref.value("error", std::string("?")).c_str());
    }
  }
  return out;
}

}  // namespace esam::cli
