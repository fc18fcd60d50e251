// esam: the ESAM-VK command-line tool.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "esam/error.h"

int main(int argc, char** argv) {
  CLI::App app{"ESAM-VK: online 3D instance segmentation (EmbodiedSAM) on any Vulkan device"};
  app.require_subcommand(1);

  bool info_json = false;
  auto* info = app.add_subcommand("info", "List every Vulkan device with its capabilities and the selected one");
  info->add_flag("--json", info_json, "Print JSON instead of a table");

  esam::cli::BenchOptions bench_opts;
  auto* bench = app.add_subcommand("bench", "Benchmark kernels against CPU baselines measured in the same run");
  bench->add_option("what", bench_opts.what, "gemm, copy, dispatch, sort, spconv or all (default all)")
      ->check(CLI::IsMember({"gemm", "copy", "dispatch", "sort", "spconv", "all"}));
  bench->add_option("--json", bench_opts.json_path, "Also write the results as JSON to this file");
  bench->add_option("--reps", bench_opts.reps, "Timed repetitions per case (best is reported)")->check(CLI::Range(1, 1000));
  bench->add_flag("--quick", bench_opts.quick, "Small sizes: a smoke test, not a measurement");

  CLI11_PARSE(app, argc, argv);
  try {
    if (*info) return esam::cli::run_info(info_json);
    if (*bench) return esam::cli::run_bench(bench_opts);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "esam: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
