#pragma once
// Workgroup grids for 1-D problems: the groups are spread over x and y because one dispatch dimension
// holds at most 65535 workgroups (shaders read the flat index back with shaders/flat_grid.glsl).
#include <cstdint>
#include <string>

#include "esam/error.h"

namespace esam::ops::detail {

struct Grid {
  uint32_t x = 0, y = 0;
};

inline Grid flat_grid(uint64_t groups, const char* where) {
  constexpr uint64_t kMaxDim = 65535;
  require(groups <= kMaxDim * kMaxDim, where, std::to_string(groups) + " workgroups do not fit a 65535x65535 grid");
  if (groups == 0) return {0, 0};
  const uint64_t x = groups < kMaxDim ? groups : kMaxDim;
  return {uint32_t(x), uint32_t((groups + x - 1) / x)};
}

inline uint64_t ceil_div(uint64_t a, uint64_t b) { return (a + b - 1) / b; }

// Index math in the shaders is 32-bit; the flat element index must stay below 2^31 so that "+4" never wraps.
inline void require_u32_elements(uint64_t n, const char* where, const std::string& what) {
  require(n < (uint64_t(1) << 31), where,
          what + " has " + std::to_string(n) + " elements; the kernels index with 32 bits (< 2^31)");
}

}  // namespace esam::ops::detail
