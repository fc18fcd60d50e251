#pragma once
// Sub-commands of the `esam` tool.
#include <string>
#include <vector>

namespace esam::cli {

int run_info(bool json);

struct BenchOptions {
  std::vector<std::string> what;  // gemm, copy, dispatch, sort, all
  std::string json_path;
  bool quick = false;  // small sizes (smoke test)
  int reps = 5;
};
int run_bench(const BenchOptions& o);

}  // namespace esam::cli
