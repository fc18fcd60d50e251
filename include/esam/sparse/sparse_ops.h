#pragma once
// Sparse tensor ops for the memory adapters (docs/inference.md §3.2, §3.4). Results are
// allocated in `arena`. Ops whose output size depends on the data (union, box selection) submit the
// recorder and wait to read the count; the others only record.
#include <array>
#include <cstdint>

#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// [a | b] per row: a f32 [V, Ca], b f32 [V, Cb] on the same coordinates -> f32 [V, Ca + Cb].
gpu::Tensor concat_channels(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& a, const gpu::Tensor& b);

// Union of the coordinate sets of a and b (same channels and stride). Output order: a's voxels in a's
// order, then b's voxels whose coordinate a lacks, in b's order. Features: channel-wise max (union_max)
// or sum (union_add) where both exist, the present side's features where one is missing (max over
// one value; the missing side counts as 0 for the sum). Coordinates within a set must be distinct.
// Submits and waits.
SparseTensor union_max(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& a, const SparseTensor& b);
SparseTensor union_add(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& a, const SparseTensor& b);

// The voxels with lo <= coord <= hi on every axis (inclusive, in the tensor's coordinate units), in
// their original order. Submits and waits.
SparseTensor select_box(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t, const std::array<int32_t, 3>& lo,
                        const std::array<int32_t, 3>& hi);

// Mean of the features over all voxels: f32 [1, C] (zeros for an empty tensor).
gpu::Tensor mean_features(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t);

// Exact features at query coordinates (i32 [m, 4]): f32 [m, C], zero rows where t has no voxel.
gpu::Tensor features_at(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t, const gpu::Tensor& queries);

// Voxel features to points ("slice"): out[i] = voxel_feats[point_voxel[i]], f32 [N, C].
gpu::Tensor slice_to_points(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& voxel_feats,
                            const gpu::Tensor& point_voxel);

}  // namespace esam::sparse
