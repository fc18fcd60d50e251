// esam bench sort: placeholder until the radix sort lands (reports not measured).
#include <cstdio>

#include "cli/bench_cases.h"

namespace esam::cli {

nlohmann::json bench_sort(gpu::Context&, const BenchOptions&) {
  std::printf("\nsort: not built yet\n");
  return {{"measured", false}};
}

}  // namespace esam::cli
