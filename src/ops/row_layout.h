#pragma once
// Lane layout of the row kernels (shaders/rows.glsl): LANES cooperating invocations per row (a power of
// two up to the workgroup size), WG / LANES rows per workgroup, on a 2-D grid.
// More lanes only pay when rows alone cannot fill the device: each extra lane level costs a barrier per
// reduction, and on a CPU driver (lavapipe) barriers and shared memory are expensive while one lane per
// row is fully vectorised. So rows go first, and a row is split only until rows * LANES reaches a
// device-dependent parallelism target, never below kMinUnitsPerLane units (elements or RGBA texels) per lane.
#include <cstdint>

#include <string>

#include "esam/error.h"
#include "esam/gpu/caps.h"
#include "ops/flat_grid.h"

namespace esam::ops::detail {

constexpr uint32_t kRowWorkgroup = 64;  // <= ESAM_ROWS_MAX_WG of shaders/rows.glsl
static_assert(kRowWorkgroup <= 256 && (kRowWorkgroup & (kRowWorkgroup - 1)) == 0);
constexpr uint64_t kMinUnitsPerLane = 8;
constexpr uint64_t kCpuParallelism = 8 * kRowWorkgroup;  // a few workgroups per worker thread
constexpr uint64_t kGpuParallelism = 1u << 16;           // enough invocations to hide memory latency

struct RowLayout {
  uint32_t lanes = 1;
  Grid grid;
};

// The row kernels make up to three passes over a lane's share of the row, each within a third of the
// device's loop budget per invocation (DeviceCaps::loop_budget).
inline RowLayout row_layout(const gpu::DeviceCaps& caps, uint64_t rows, uint64_t units, const char* where) {
  const bool cpu = caps.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  const uint64_t target = cpu ? kCpuParallelism : kGpuParallelism;
  const uint64_t pass_budget = caps.loop_budget / 3;
  RowLayout l;
  while (l.lanes < kRowWorkgroup && rows * l.lanes < target && units >= 2 * l.lanes * kMinUnitsPerLane) l.lanes *= 2;
  while (caps.loop_budget && l.lanes < kRowWorkgroup && ceil_div(units, l.lanes) > pass_budget) l.lanes *= 2;
  if (caps.loop_budget && ceil_div(units, l.lanes) > pass_budget)
    esam::fail(where, "rows of " + std::to_string(units) + " texels exceed what one workgroup can loop over on " +
                          caps.name + " (" + caps.loop_limit_note() + "); split the rows");
  l.grid = flat_grid(ceil_div(rows, kRowWorkgroup / l.lanes), where);
  return l;
}

}  // namespace esam::ops::detail
