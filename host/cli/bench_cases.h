#pragma once
// The benchmark cases of `esam bench`; each prints a table and returns its figures as JSON.
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "esam/gpu/context.h"
#include "esam/gpu/recorder.h"

#define EIGEN_WORLD_VERSION_FOR_BENCH 3

namespace esam::cli {

nlohmann::json bench_gemm(gpu::Context& ctx, const BenchOptions& o);
nlohmann::json bench_copy(gpu::Context& ctx, const BenchOptions& o);
nlohmann::json bench_dispatch(gpu::Context& ctx, const BenchOptions& o);
nlohmann::json bench_sort(gpu::Context& ctx, const BenchOptions& o);
nlohmann::json bench_spconv(gpu::Context& ctx, const BenchOptions& o);
// The sparse-conv kernels on full 27-offset tables (bench_spconv_full.cpp), beside the run's dense GEMM rate.
nlohmann::json bench_spconv_full_tables(gpu::Context& ctx, const BenchOptions& o, double dense_gflops);
nlohmann::json bench_model(gpu::Context& ctx, const BenchOptions& o);
// SAM: encoder, batched decoder, the automatic mask generator, beside the PyTorch reference (bench_sam.cpp).
nlohmann::json bench_sam(gpu::Context& ctx, const BenchOptions& o);

// A recording streamed through the whole online session (2D masks, superpoints, network, merge), frames
// prepared in order and overlapped with the device, per-frame latency beside the stage sums (bench_stream.cpp).
nlohmann::json bench_stream(gpu::Context& ctx, const BenchOptions& o);

// Uploads uniform random values in [-1, 1) (seeded) into an f32 tensor.
void fill_random(gpu::Context& ctx, const gpu::Tensor& t, uint32_t seed);

// Best GPU time (µs) of one dispatch labelled `label` among the recorder's last timings.
double best_gpu_us(const gpu::Recorder& rec, const std::string& label);

// Runs `command` (a baseline tool) with its output in `log_path`, then reads the JSON it wrote to
// `json_path`; on failure {"error": "<name> failed (exit N): <the log's start>"}.
nlohmann::json run_json_tool(const std::string& command, const std::string& json_path, const std::string& log_path,
                             const std::string& name);

// Total GPU time (µs) of every dispatch among the recorder's last timings.
double gpu_total_us(const gpu::Recorder& rec);

}  // namespace esam::cli
