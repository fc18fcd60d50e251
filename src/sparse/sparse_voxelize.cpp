// Voxelisation: voxel coordinates per point (sparse_voxel_coords), unique() in first-occurrence order
// (sparse_detail.h), then the per-voxel feature mean with ops::segment_reduce. One submit at the end
// reads the voxel count and the range flag.
#include "esam/sparse/sparse_voxelize.h"

#include <cmath>

#include "esam/error.h"
#include "esam/ops/segment.h"
#include "ops/kernel_util.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

using gpu::DType;
using gpu::Tensor;

namespace {
struct CoordsPush {
  uint32_t n;
  float inv;
};
}  // namespace

Voxelization voxelize(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& points, const Tensor& feats,
                      float voxel_size) {
  const char* where = "voxelize";
  require(points.dtype == DType::f32 && points.shape.size() == 2 && points.shape[1] == 3, where,
          "points must be f32 [N, 3], got " + points.describe());
  require(feats.dtype == DType::f32 && feats.shape.size() == 2 && feats.shape[0] == points.shape[0], where,
          "feats must be f32 [N, C] with one row per point, got " + feats.describe() + " for " + points.describe());
  require(std::isfinite(voxel_size) && voxel_size > 0, where,
          "voxel_size must be positive, got " + std::to_string(voxel_size));
  require(points.shape[0] < (int64_t(1) << 30), where, "too many points: " + points.describe());
  const int64_t N = points.shape[0], C = feats.shape[1];
  // float32 reciprocal as in the reference (x * 50.0f for 2 cm, not x / 0.02).
  const float inv = float(1.0 / double(voxel_size));

  Voxelization v;
  v.voxels.stride = 1;
  Tensor coords_out = arena.tensor(DType::i32, {N, 4});
  Tensor feats_out = arena.tensor(DType::f32, {N, C});
  v.point_voxel = arena.tensor(DType::i32, {N});
  if (N == 0) {
    v.voxels.coords = coords_out;
    v.voxels.feats = feats_out;
    return v;
  }
  const Tensor point_coords = rec.scratch(DType::i32, {N, 4});
  const Tensor err = rec.scratch(DType::u32, {1});
  const Tensor count = rec.scratch(DType::u32, {1});
  rec.fill(err, 0);
  detail::dispatch_1d(rec, "sparse_voxel_coords", {gpu::in(points), gpu::out(point_coords), gpu::inout(err)},
                      CoordsPush{uint32_t(N), inv}, uint64_t(N), where);
  detail::unique_coords(rec, point_coords, coords_out, v.point_voxel, count, where);
  // Segments beyond the voxel count are empty (mean 0) and cut below.
  if (C > 0) ops::segment_reduce(rec, feats, v.point_voxel, feats_out, ops::SegmentOp::mean);
  rec.run();
  const uint32_t bad = detail::download_u32(rec.context(), err);
  const uint32_t V = detail::download_u32(rec.context(), count);
  require(bad == 0, where,
          "a point lies outside the supported voxel range [-2^20, 2^20] per axis (or is NaN/inf) at voxel size " +
              std::to_string(voxel_size));
  v.voxels.coords = detail::first_rows(coords_out, V);
  v.voxels.feats = detail::first_rows(feats_out, V);
  return v;
}

}  // namespace esam::sparse
