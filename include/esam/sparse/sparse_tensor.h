#pragma once
// Sparse voxel tensors with MinkowskiEngine semantics (docs/inference.md §3.1–3.2).
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::sparse {

// Integer voxel coordinates in base-voxel units (multiples of the tensor stride), one row per voxel:
// i32 [V, 4] = (x, y, z, 0). The 4th lane keeps rows 16-byte aligned for RGBA32I texel reads.
// Supported range: |x|, |y|, |z| < 2^20 voxels (checked where coordinates are made).
struct SparseTensor {
  gpu::Tensor coords;  // i32 [V, 4]
  gpu::Tensor feats;   // f32 [V, C]
  uint32_t stride = 1;

  uint32_t size() const { return coords.shape.empty() ? 0u : uint32_t(coords.shape[0]); }
  uint32_t channels() const { return feats.shape.size() == 2 ? uint32_t(feats.shape[1]) : 0u; }
};

// Output-stationary kernel map: for output voxel o and kernel index k (x fastest, docs/inference.md §3.2),
// neighbors[o * volume + k] is the input voxel row that contributes through W[k], or -1.
// volume = 1 with `identity` set means out[o] = in[o] (1×1 convs, no table is stored).
struct KernelMap {
  uint32_t volume = 0;  // K³
  uint32_t n_in = 0, n_out = 0;
  bool identity = false;
  gpu::Tensor neighbors;  // i32 [n_out, volume] (absent when identity)
  // Tile plan for the convolution (esam/sparse/sparse_tile_plan.h): the offsets split into `parts` runs of
  // `part_volume`; order u32 [parts, n_out] holds q · n_out + row for part q, its rows stably sorted by which
  // of the part's offsets they have. parts = 0: no plan (identity maps, unplanned maps).
  uint32_t parts = 0, part_volume = 0;
  gpu::Tensor order;
  // Every output row has at most one present offset (set by upsample_map: one coarse source per fine voxel).
  // The convolution then writes each row's result once instead of accumulating it; a map that breaks this
  // promise gets wrong results, so only builders that guarantee it set it.
  bool one_pair_per_row = false;
};

}  // namespace esam::sparse
