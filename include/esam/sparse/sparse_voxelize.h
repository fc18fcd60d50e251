#pragma once
// Voxelisation with MinkowskiEngine semantics (docs/inference.md §3.1): voxel coordinate
// c = floor(float32(x) * float32(1 / voxel_size)) per axis (a true floor), one voxel per distinct
// coordinate, voxel features = unweighted mean of its points' features.
//
// Voxel order (deterministic): by first occurrence, i.e. voxel v is the v-th distinct coordinate met
// when walking the points in input order. Supported coordinate range: [-2^20, 2^20] per axis; a point
// outside it (or NaN/inf) is an error.
#include <cstdint>

#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

struct Voxelization {
  SparseTensor voxels;      // stride 1; coords i32 [V, 4], feats f32 [V, C]
  gpu::Tensor point_voxel;  // i32 [N]: voxel of each point (for slicing features back to points)
};

// points: f32 [N, 3] xyz in metres; feats: f32 [N, C]. The outputs are allocated in `arena` (for N
// rows: the voxel count is only known on the GPU, the tensors are cut to V rows). Submits the recorder
// (with whatever was recorded before) and waits, to read the voxel count and the range check.
Voxelization voxelize(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& points, const gpu::Tensor& feats,
                      float voxel_size);

}  // namespace esam::sparse
