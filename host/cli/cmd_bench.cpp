// esam bench: kernel throughput on the selected device, each figure beside a CPU baseline measured in the
// same run (Eigen SGEMM with 2 threads, memcpy, std::stable_sort), with the device named.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "baseline/cpu_baseline.h"
#include "cli/bench_cases.h"
#include "cli/commands.h"
#include "esam/error.h"

namespace esam::cli {

int run_bench(const BenchOptions& o) {
  std::vector<std::string> what = o.what;
  if (what.empty() || std::find(what.begin(), what.end(), "all") != what.end()) {
    what = {"gemm", "copy", "dispatch", "sort", "spconv"};
    if (!o.weights_path.empty()) what.push_back("model");  // the model needs a weights file
    what.push_back("sam");                                 // the installed SAM weights; --quick: the tiny test model
  }
  // Benchmarks pin a CPU driver's workers (small dispatches' times depend on their placement);
  // ESAM_PIN_CPU_THREADS=0 turns it off.
  gpu::ContextOptions pinned;
  pinned.pin_cpu_driver_threads = true;
  gpu::ContextOptions co = gpu::ContextOptions::from_env(pinned);
  gpu::Context ctx(co);
  const auto& c = ctx.caps();
  nlohmann::json out = {{"device", c.name},
                        {"device_type", c.type},
                        {"driver", c.driver_name + " " + c.driver_info},
                        {"cpu_baseline", std::string("Eigen ") + std::to_string(EIGEN_WORLD_VERSION_FOR_BENCH) + " (" +
                                             baseline::eigen_simd() + "), 2 threads; memcpy; std::stable_sort"},
                        {"quick", o.quick}};
  std::printf("device: %s (%s), %s %s\n", c.name.c_str(), c.type.c_str(), c.driver_name.c_str(), c.driver_info.c_str());
  if (c.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU) {  // the workers' placement moves small dispatches' times
    const auto& pin = ctx.driver_threads();
    std::string cpus;
    for (size_t i = 0; i < pin.cpus.size(); ++i) cpus += (i ? "," : "") + std::to_string(pin.cpus[i]);
    if (!co.pin_cpu_driver_threads)
      std::printf("driver threads: not pinned (ESAM_PIN_CPU_THREADS=0)\n");
    else if (pin.cpus.empty())
      std::printf("driver threads: not pinned (%s)\n", pin.note.c_str());
    else
      std::printf("driver threads: %zu compute workers pinned to CPUs %s\n", pin.workers.size(), cpus.c_str());
    out["driver_threads_pinned"] = pin.cpus;
  }
  if (o.quick) std::printf("(--quick: small sizes, a smoke test; the figures are not measurements)\n");
  for (const auto& w : what) {
    if (w == "gemm") out["gemm"] = bench_gemm(ctx, o);
    if (w == "copy") out["copy"] = bench_copy(ctx, o);
    if (w == "dispatch") out["dispatch"] = bench_dispatch(ctx, o);
    if (w == "sort") out["sort"] = bench_sort(ctx, o);
    if (w == "spconv") out["spconv"] = bench_spconv(ctx, o);
    if (w == "model") out["model"] = bench_model(ctx, o);
    if (w == "sam") out["sam"] = bench_sam(ctx, o);
    if (w == "stream") out["stream"] = bench_stream(ctx, o);
  }
  if (!o.json_path.empty()) {
    std::ofstream f(o.json_path);
    if (!f) fail("bench", "cannot write " + o.json_path);
    f << out.dump(2) << "\n";
    std::printf("wrote %s\n", o.json_path.c_str());
  }
  return 0;
}

namespace {
const Command bench_command(20, [](CLI::App& app) -> Command::Run {
  auto o = std::make_shared<BenchOptions>();
  auto* sub = app.add_subcommand("bench", "Benchmark kernels against CPU baselines measured in the same run");
  sub->add_option("what", o->what,
                  "gemm, copy, dispatch, sort, spconv, model, sam, stream or all (default all: all but stream; model "
                  "only with --weights)")
      ->check(CLI::IsMember({"gemm", "copy", "dispatch", "sort", "spconv", "model", "sam", "stream", "all"}));
  sub->add_option("--json", o->json_path, "Also write the results as JSON to this file");
  sub->add_option("--reps", o->reps, "Timed repetitions per case (best is reported)")->check(CLI::Range(1, 1000));
  sub->add_option("--layers", o->layers,
                  "spconv: only the layers whose name contains one of these strings (tuning sweeps)")
      ->delimiter(',');
  sub->add_flag("--quick", o->quick, "Small sizes: a smoke test, not a measurement");
  sub->add_option("--weights", o->weights_path,
                  "model, stream: weights file (safetensors, official keys; stream without: the geometric baseline)");
  sub->add_option(
      "--frames", o->frames_dir,
      "model: recording to take two frames from; stream: the recording to stream (default livingroom1-micro)");
  sub->add_option("--stream-frames", o->stream_frames, "stream: frames of the recording to stream (default 30)")
      ->check(CLI::Range(1, 100000));
  sub->add_option("--masks", o->masks,
                  "stream: 2D masks as for esam run: segmenter (default), sam, auto or a mask folder");
  sub->add_option("--rounds", o->rounds,
                  "stream: rounds of (in order, overlapped); the last round is reported (default 2)")
      ->check(CLI::Range(1, 20));
  sub->add_option("--points", o->points, "model, stream: points per frame (default 20000)")
      ->check(CLI::Range(100, 1000000));
  sub->add_flag("--no-reference", o->no_reference, "model, sam: skip the PyTorch-on-CPU baseline");
  sub->add_option("--sam-weights", o->sam_weights,
                  "sam: SAM weights (default: models/sam/minisam.safetensors; --quick: the tiny test model)");
  sub->add_option("--dump", o->dump_dir,
                  "model: write both frames' inputs and stage dumps here (compare with tools/reference)");
  return [o] { return run_bench(*o); };
});
}  // namespace

}  // namespace esam::cli
