// Tile plans: per (part, row) offset masks (shaders/sparse_tile_keys.comp), then a stable radix argsort of
// (part, mask), which keeps each part's rows together and in their original order within a mask.
#include "esam/sparse/sparse_tile_plan.h"

#include <algorithm>
#include <string>

#include "esam/error.h"
#include "esam/ops/sort.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

namespace {
struct KeysPush {
  uint32_t n_out, volume, part_volume, parts;
};
// The one-workgroup path keeps the bins in shared memory (16 KiB of the 32 KiB lavapipe has), and its lanes
// loop over all entries: it is taken only where a lane's count (below) stays within the device's loop budget
// per invocation (DeviceCaps::loop_budget).
constexpr uint32_t kSmallBins = 4096;

// Loop iterations of one lane of sparse_tile_plan_small.comp with W lanes: the key loop (and its offset loop),
// the bin clear, the scan's two segment loops and its prefix, the placement loop (and its rank loop).
uint64_t small_plan_iterations(uint64_t entries, uint64_t bins, uint64_t part_volume, uint64_t W) {
  const uint64_t steps = (entries + W - 1) / W, bin_steps = (bins + W - 1) / W;
  return steps * (part_volume + 2) + 3 * (bin_steps + 1) + W + steps * (W + 2) + 8;
}
}  // namespace

void plan_tiles(gpu::Recorder& rec, gpu::Arena& arena, KernelMap& map, uint32_t part_volume, uint32_t small_max) {
  require(part_volume <= 28, "plan_tiles", "part_volume must be in [0, 28], got " + std::to_string(part_volume));
  map.parts = map.part_volume = 0;
  const uint32_t pv = map.identity ? 0 : std::min(part_volume, map.volume);
  if (pv == 0 || map.n_out == 0) return;
  const uint32_t parts = (map.volume + pv - 1) / pv;
  uint32_t part_bits = 0;
  while ((1u << part_bits) < parts) ++part_bits;
  require(pv + part_bits <= 32, "plan_tiles",
          std::to_string(parts) + " parts of " + std::to_string(pv) + " offsets do not fit a 32-bit key");
  const uint64_t n = uint64_t(map.n_out) * parts;
  ops::detail::require_u32_elements(n, "plan_tiles", "the plan");
  const gpu::Tensor keys = rec.scratch(gpu::DType::u32, {int64_t(n)});
  map.order = arena.tensor(gpu::DType::u32, {int64_t(parts), int64_t(map.n_out)});
  const KeysPush push{map.n_out, map.volume, pv, parts};
  const uint64_t bins = uint64_t(parts) << pv;
  const auto& caps = rec.context().caps();
  // The one-workgroup kernel needs its workgroup to be exactly one subgroup of a fixed size.
  const bool one_subgroup = caps.subgroup_shuffle && caps.subgroup_size >= 4 && caps.subgroup_size <= 64 &&
                            caps.min_subgroup_size == caps.max_subgroup_size;
  if (caps.one_subgroup_workgroups && one_subgroup && n <= small_max && bins <= kSmallBins &&
      caps.loops_within_budget(small_plan_iterations(n, bins, pv, caps.subgroup_size))) {
    rec.dispatch(rec.context().pipeline("sparse_tile_plan_small",
                                        {{"local_size_x", caps.subgroup_size}, {"BINS", uint32_t(bins)}}),
                 {gpu::in(map.neighbors), gpu::inout(keys), gpu::out(map.order)}, push, 1, 1, 1,
                 "sparse_tile_plan_small");
  } else {
    detail::dispatch_1d(rec, "sparse_tile_keys", {gpu::in(map.neighbors), gpu::out(keys)}, push, n, "plan_tiles");
    const gpu::Tensor sorted_keys = rec.scratch(gpu::DType::u32, {int64_t(n)});
    ops::argsort_u32(rec, keys, sorted_keys, map.order, pv + part_bits);
  }
  map.parts = parts;
  map.part_volume = pv;
}

}  // namespace esam::sparse
