#pragma once
// Kernel maps with MinkowskiEngine conventions (docs/inference.md §3.2): kernel index k has
// the x axis fastest (i_x = k % K, i_y = k / K % K, i_z = k / K²); odd K offsets are centred,
// (i - K/2) · dilation · s; the K = 2 stride-2 offsets are i · s (not centred). Tensor strides are
// powers of two. Coordinates must be multiples of the tensor stride s.
#include <cstdint>

#include "esam/gpu/caps.h"
#include "esam/sparse/sparse_hash.h"
#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// Submanifold (stride-1) map at tensor stride s: output set = input set, neighbors[o, k] = row of
// coords[o] + offset_k, or -1. K = 1 gives the identity map (no table). K odd in [1, 7].
// The coordinates must be unique, as a sparse tensor's are (voxelize and downsample_map make unique sets):
// each lookup fills the entries of both opposite offsets, and the centre entry is the row itself.
// The table is allocated in `arena`; only records (no submit). `hash`, if given, is a complete table over
// exactly `coords` (e.g. CoordinateManager's, or a Downsampling's): the map then skips building its own.
KernelMap submanifold_map(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& coords, uint32_t stride, uint32_t K,
                          uint32_t dilation = 1, const CoordHash* hash = nullptr);

// Stride-2, K = 2 down-sampling from tensor stride s to 2s.
struct Downsampling {
  gpu::Tensor coords;   // i32 [n_out, 4]: unique(floor(c / 2s) · 2s), ordered by first input voxel
  uint32_t stride = 0;  // 2s
  KernelMap map;        // [n_out, 8]: output o gathers input o + i·s with k = i_x + 2 i_y + 4 i_z
  // A hash table over `coords` (in the arena) where the build leaves one as a by-product (the one-workgroup
  // path); capacity 0 where it does not (then whoever needs one builds it).
  CoordHash hash;
};
// Outputs are allocated in `arena` for n_in rows and cut to n_out. Submits the recorder and waits (the
// output count sizes the result). On CPU drivers, inputs of at most `fused_max` rows take a one-workgroup
// kernel (one dispatch instead of ~10; the same result); other inputs and GPUs the parallel path.
constexpr uint32_t kFusedDownMax = 16384;
constexpr uint32_t kMaxFusedProbeBudget = 6800;
struct DownsampleTuning {
  uint32_t fused_max = kFusedDownMax;  // 0: always the parallel path
  // Hash probes one lane of the one-workgroup kernel may spend (the CPU drivers' loop limit per invocation,
  // DeviceCaps::max_loop_iterations, which its 8 lanes share); past it the map is redone on the parallel
  // path. Tests lower it to exercise that fallback; at most kMaxFusedProbeBudget.
  uint32_t fused_probe_budget = 6800;
};
Downsampling downsample_map(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& coords, uint32_t stride,
                            const DownsampleTuning& tuning = {});
// Whether downsample_map takes the one-workgroup kernel on this device (for inputs of at most fused_max
// rows): CPU drivers whose subgroups are a fixed 8 lanes (lavapipe at its default 256-bit vectors).
bool one_workgroup_downsampling(const gpu::DeviceCaps& caps);

// Transposed stride-2, K = 2 map from the coarse set (stride 2s) onto the given fine set (stride s,
// e.g. the encoder's skip coordinates): every fine p has one source q = floor(p / 2s) · 2s, so
// neighbors[p, k] = row of q in coarse_coords for k from i = (p - q) / s, and -1 for the other 7 k
// (also -1 everywhere when the coarse set lacks q). n_in = coarse rows, n_out = fine rows. Only records.
// `coarse_hash`, if given, is a complete table over exactly `coarse_coords`.
KernelMap upsample_map(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& coarse_coords,
                       const gpu::Tensor& fine_coords, uint32_t fine_stride, const CoordHash* coarse_hash = nullptr);

}  // namespace esam::sparse
