// Kernel maps: hash of the input coordinates, then per (output, offset) lookups (submanifold), a
// scatter from the input side after unique() of the parents (down-sampling), or one lookup per fine
// voxel (up-sampling).
#include "esam/sparse/sparse_kernel_map.h"

#include <algorithm>
#include <bit>

#include "esam/error.h"
#include "esam/sparse/sparse_hash.h"
#include "esam/sparse/sparse_tile_plan.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

using gpu::DType;
using gpu::Tensor;

namespace {

struct CoarsenPush {
  uint32_t n;
  int32_t keep;
};
struct DownPush {
  uint32_t n;
  int32_t keep, log2s;
};
struct FusedDownPush {
  uint32_t n;
  int32_t keep, log2s;
  uint32_t mask;
};
struct SubmanifoldPush {
  uint32_t n;
  int32_t step;
  uint32_t mask;
};
struct UpPush {
  uint32_t n;
  int32_t keep, log2s;
  uint32_t mask;
};

void check_stride(uint32_t stride, const char* where) {
  require(detail::is_pow2(stride) && stride <= (1u << 16), where,
          "tensor stride must be a power of two up to 2^16, got " + std::to_string(stride));
}

// Parallel path: parents, unique() through the hash, then a scatter of each input into its parent's row.
void general_down_map(gpu::Recorder& rec, const Tensor& coords, uint32_t n, int32_t keep, int32_t log2s,
                      const Tensor& out_coords, const Tensor& count, const Tensor& neighbors, const char* where) {
  const Tensor parent = rec.scratch(DType::i32, {int64_t(n)});
  const Tensor parents = rec.scratch(DType::i32, {int64_t(n), 4});
  detail::dispatch_1d(rec, "sparse_coarsen", {gpu::in(coords, 4), gpu::out(parents)}, CoarsenPush{n, keep}, n, where);
  detail::unique_coords(rec, parents, out_coords, parent, count, where);
  rec.fill(neighbors, 0xFFFFFFFFu);
  detail::dispatch_1d(rec, "sparse_down_map", {gpu::in(coords, 4), gpu::in(parent), gpu::out(neighbors)},
                      DownPush{n, keep, log2s}, n, where);
}

// Lanes of the one-workgroup path: one SIMD vector of llvmpipe (fewer lanes run faster there than 64 or 256).
// With at most kFusedDownMax rows (2,048 per lane), the probe budget (at most kMaxFusedProbeBudget per lane,
// 8 lanes per invocation) and the clears, an invocation stays within the CPU drivers' loop limit (below).
constexpr uint32_t kFusedDownLanes = 8;
// Inputs up to this many rows have the one-workgroup kernel clear its table and neighbours itself.
constexpr uint32_t kFusedClearMax = 4096;

// The caller's table over `coords`, or a new one in the recorder's scratch. A given table must be over exactly
// these rows (the same tensor), or its lookups would return rows of another set.
CoordHash table_over(gpu::Recorder& rec, const CoordHash* given, const Tensor& coords, const char* where) {
  if (!given) return hash_build(rec, coords);
  require(given->capacity > 0 && given->keys.view.valid() && given->keys.view.buffer() == coords.view.buffer() &&
              given->keys.view.offset == coords.view.offset && given->keys.shape == coords.shape,
          where, "the given hash table is not over these coordinates (" + coords.describe() + ")");
  return *given;
}

// The one-workgroup down-sampling packs a table slot (< capacity = bit_ceil(2n)) into 16 bits.
static_assert(kFusedDownMax <= (1u << 15), "sparse_down_map_fused.comp packs hash slots in 16 bits");
static_assert(kFusedDownMax / kFusedDownLanes <= 2048 &&
                  kFusedDownLanes * (kMaxFusedProbeBudget + 1) + 8200 + 2304 < gpu::DeviceCaps::kCpuDriverLoopLimit,
              "sparse_down_map_fused.comp's loops would pass the CPU drivers' loop limit per invocation");

}  // namespace

KernelMap submanifold_map(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& coords, uint32_t stride, uint32_t K,
                          uint32_t dilation, const CoordHash* hash) {
  const char* where = "submanifold_map";
  const uint32_t n = detail::coord_rows(coords, where, "coords");
  check_stride(stride, where);
  require(K % 2 == 1 && K <= 7, where, "submanifold kernels have odd K in [1, 7], got " + std::to_string(K));
  require(dilation >= 1 && dilation <= 64, where, "dilation must be in [1, 64], got " + std::to_string(dilation));
  KernelMap m;
  m.volume = K * K * K;
  m.n_in = m.n_out = n;
  if (K == 1) {
    m.identity = true;
    return m;
  }
  m.neighbors = arena.tensor(DType::i32, {int64_t(n), int64_t(m.volume)});
  if (n == 0) return m;
  const CoordHash h = table_over(rec, hash, coords, where);
  // Symmetric lookups (shaders/sparse_submanifold_query.comp): the coordinates of a sparse tensor are unique.
  rec.fill(m.neighbors, 0xFFFFFFFFu);
  detail::dispatch_1d(rec, "sparse_submanifold_query", {gpu::in(coords, 4), gpu::in(h.table), gpu::inout(m.neighbors)},
                      SubmanifoldPush{n, int32_t(dilation * stride), h.capacity - 1}, n, where, {{"K", K}});
  return m;
}

// The one-workgroup kernel synchronises its lanes with subgroup barriers (workgroup barriers make llvmpipe run
// a kernel as a coroutine), so its workgroup must be one subgroup of exactly kFusedDownLanes lanes (its loop
// bounds assume that many).
bool one_workgroup_downsampling(const gpu::DeviceCaps& caps) {
  return caps.one_subgroup_workgroups && caps.workgroup_is_one_subgroup(kFusedDownLanes);
}

Downsampling downsample_map(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& coords, uint32_t stride,
                            const DownsampleTuning& tuning) {
  const char* where = "downsample_map";
  const uint32_t n = detail::coord_rows(coords, where, "coords");
  check_stride(stride, where);
  const int32_t keep = ~int32_t(2 * stride - 1);
  const int32_t log2s = std::countr_zero(stride);
  Downsampling d;
  d.stride = 2 * stride;
  d.map.volume = 8;
  d.map.n_in = n;
  Tensor out_coords = arena.tensor(DType::i32, {int64_t(n), 4});
  Tensor neighbors = arena.tensor(DType::i32, {int64_t(n), 8});
  if (n == 0) {
    d.coords = out_coords;
    d.map.neighbors = neighbors;
    return d;
  }
  Tensor count = rec.scratch(DType::u32, {1});
  bool parallel = !(one_workgroup_downsampling(rec.context().caps()) && n <= std::min(tuning.fused_max, kFusedDownMax));
  if (!parallel) {
    // One workgroup does it all, the same result as the parallel path (the tests check both). On CPU
    // drivers it saves about ten dispatches; GPUs keep the parallel path.
    const uint32_t capacity = hash_capacity(n);
    const Tensor table = arena.tensor(DType::u32, {capacity});  // kept: it ends as a hash of the output
    const Tensor rep = rec.scratch(DType::i32, {int64_t(n)});
    const Tensor rank = rec.scratch(DType::i32, {int64_t(n)});
    const Tensor over_budget = rec.scratch(DType::u32, {1});
    // The empty table and the absent neighbours (both 0xFFFFFFFF: ESAM_HASH_EMPTY and -1): up to
    // kFusedClearMax rows the kernel clears them itself (see CLEARS in the shader); above, fills (a memset
    // on CPU drivers), one where the table was allocated right after the neighbours in one block.
    const bool clears = n <= kFusedClearMax;
    if (!clears) {
      const VkDeviceSize nb_end = neighbors.view.offset + neighbors.bytes();
      if (table.view.block == neighbors.view.block && table.view.offset >= nb_end &&
          table.view.offset - nb_end < 4096) {
        Tensor both = neighbors;
        both.dtype = DType::u32;
        both.shape = {int64_t((table.view.offset + table.bytes() - neighbors.view.offset) / 4)};
        both.view.size = both.bytes();
        rec.fill(both, 0xFFFFFFFFu);
      } else {
        rec.fill(table, 0xFFFFFFFFu);
        rec.fill(neighbors, 0xFFFFFFFFu);
      }
    }
    const uint32_t budget = std::clamp(tuning.fused_probe_budget, 1u, kMaxFusedProbeBudget);
    rec.dispatch(rec.context().pipeline(
                     "sparse_down_map_fused",
                     {{"local_size_x", kFusedDownLanes}, {"PROBE_BUDGET", budget}, {"CLEARS", clears ? 1u : 0u}}),
                 {gpu::in(coords, 4), gpu::inout(table), gpu::inout(rep), gpu::inout(rank), gpu::out(out_coords),
                  gpu::inout(neighbors), gpu::out(count), gpu::out(over_budget), gpu::out(table), gpu::out(neighbors)},
                 FusedDownPush{n, keep, log2s, capacity - 1}, 1, 1, 1, "sparse_down_map_fused");
    rec.run();
    parallel = detail::download_u32(rec.context(), over_budget) != 0;  // probes too long for one invocation
    if (parallel) {  // the run recycled the scratch: a fresh counter for the redo
      count = rec.scratch(DType::u32, {1});
    } else {
      d.hash.table = table;
      d.hash.capacity = capacity;
    }
  }
  if (parallel) general_down_map(rec, coords, n, keep, log2s, out_coords, count, neighbors, where);
  rec.run();
  const uint32_t n_out = detail::download_u32(rec.context(), count);
  d.coords = detail::first_rows(out_coords, n_out);
  if (d.hash.capacity > 0) d.hash.keys = d.coords;
  d.map.n_out = n_out;
  d.map.neighbors = detail::first_rows(neighbors, n_out);
  return d;
}

KernelMap upsample_map(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& coarse_coords, const Tensor& fine_coords,
                       uint32_t fine_stride, const CoordHash* coarse_hash) {
  const char* where = "upsample_map";
  const uint32_t nc = detail::coord_rows(coarse_coords, where, "coarse_coords");
  const uint32_t nf = detail::coord_rows(fine_coords, where, "fine_coords");
  check_stride(fine_stride, where);
  KernelMap m;
  m.volume = 8;
  m.n_in = nc;
  m.n_out = nf;
  m.neighbors = arena.tensor(DType::i32, {int64_t(nf), 8});
  m.one_pair_per_row = true;  // sparse_up_map.comp writes at most one entry per fine row
  if (nf == 0) return m;
  if (nc == 0) {
    rec.fill(m.neighbors, 0xFFFFFFFFu);
    return m;
  }
  const CoordHash h = table_over(rec, coarse_hash, coarse_coords, where);
  const UpPush push{nf, ~int32_t(2 * fine_stride - 1), int32_t(std::countr_zero(fine_stride)), h.capacity - 1};
  detail::dispatch_1d(rec, "sparse_up_map",
                      {gpu::in(h.keys, 4), gpu::in(h.table), gpu::in(fine_coords, 4), gpu::out(m.neighbors)}, push, nf,
                      where);
  // One part of the 8 offsets: each fine row has one, so its tile rows share it (sparse_tile_plan.h).
  plan_tiles(rec, arena, m, nf <= kTilePlanMaxUpRows ? 8 : 0);
  return m;
}

}  // namespace esam::sparse
