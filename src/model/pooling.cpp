// Geometric-aware pooling (docs/inference.md §4) from the generic ops plus two small kernels (model/decoder_kernels.h).
#include "esam/model/pooling.h"

#include <string>
#include <vector>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gather.h"
#include "esam/ops/gemm.h"
#include "esam/ops/layernorm.h"
#include "esam/ops/segment.h"
#include "esam/ops/sort.h"
#include "model/decoder_kernels.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

void check_superpoints(const std::vector<int32_t>& ids, int32_t M, const std::string& what) {
  require(M >= 1, what.c_str(), "a frame needs at least one superpoint, got " + std::to_string(M));
  require(!ids.empty(), what.c_str(), "a frame needs at least one point");
  std::vector<uint8_t> used(size_t(M), 0);
  for (size_t j = 0; j < ids.size(); ++j) {
    require(ids[j] >= 0 && ids[j] < M, what.c_str(),
            "superpoint id " + std::to_string(ids[j]) + " of point " + std::to_string(j) + " is outside [0, " +
                std::to_string(M) + ")");
    used[size_t(ids[j])] = 1;
  }
  for (int32_t s = 0; s < M; ++s)
    require(used[size_t(s)], what.c_str(),
            "superpoint ids must be contiguous: id " + std::to_string(s) + " of 0.." + std::to_string(M - 1) +
                " has no point");
}

PoolingResult geo_pool(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const Tensor& point_feats,
                       const Tensor& xyz, const Tensor& superpoints, int32_t num_superpoints) {
  const char* where = "geo_pool";
  auto& ctx = rec.context();
  const int64_t C = weights.config().point_dim();
  require(point_feats.dtype == DType::f32 && point_feats.shape.size() == 2 && point_feats.shape[1] == C, where,
          "point_feats must be f32 [N, " + std::to_string(C) + "], got " + point_feats.describe());
  const int64_t N = point_feats.shape[0], M = num_superpoints;
  require(N >= 1 && M >= 1, where,
          "needs at least one point and one superpoint, got N = " + std::to_string(N) + ", M = " + std::to_string(M));
  require(xyz.dtype == DType::f32 && xyz.shape == gpu::Shape{N, 3}, where,
          "xyz must be f32 [" + std::to_string(N) + ", 3], got " + xyz.describe());
  require(superpoints.dtype == DType::i32 && superpoints.numel() == N, where,
          "superpoints must be i32 [" + std::to_string(N) + "], got " + superpoints.describe());
  auto W = [&](const std::string& key, gpu::Shape shape) -> const Tensor& {
    return weights.device(ctx, "pool." + key, shape);
  };

  PoolingResult r;
  r.sp_xyz = arena.tensor(DType::f32, {M, 3});
  r.sp_feats = arena.tensor(DType::f32, {M, C});
  r.weights = arena.tensor(DType::f32, {N});
  r.point_order = arena.tensor(DType::i32, {N});
  r.sp_start = arena.tensor(DType::i32, {M + 1});
  r.superpoints = superpoints;

  // Points sorted by superpoint (stable), and where each superpoint starts, for the mask pooling
  // (docs/inference.md §5.4).
  Tensor keys = superpoints;
  keys.dtype = DType::u32;  // ids are non-negative (checked by the caller on the host)
  Tensor sorted = rec.scratch(DType::u32, {N});
  Tensor order_u = r.point_order;
  order_u.dtype = DType::u32;
  uint32_t bits = 1;
  while (bits < 32 && (uint64_t(1) << bits) < uint64_t(M)) ++bits;
  ops::argsort_u32(rec, keys, sorted, order_u, bits);
  kernels::segment_starts(rec, sorted, uint32_t(M), r.sp_start);

  // Centre, scalar diameter, normalised offsets.
  ops::segment_reduce(rec, xyz, superpoints, r.sp_xyz, ops::SegmentOp::mean);
  if (weights.config().pooling == Pooling::average) {  // the ablation: plain mean, unit weights
    rec.fill(r.weights, 0x3f800000u);                  // 1.0f
    ops::segment_reduce(rec, point_feats, superpoints, r.sp_feats, ops::SegmentOp::mean);
    return r;
  }
  Tensor hi = rec.scratch(DType::f32, {M, 3}), neg_lo = rec.scratch(DType::f32, {M, 3});
  Tensor neg_xyz = rec.scratch(DType::f32, {N, 3});
  const Tensor& minus_one = weights.device_derived(ctx, "pool#minus_one", {3}, {-1.f, -1.f, -1.f});
  ops::channel_affine(rec, xyz, &minus_one, nullptr, neg_xyz);
  ops::segment_reduce(rec, xyz, superpoints, hi, ops::SegmentOp::max);
  ops::segment_reduce(rec, neg_xyz, superpoints, neg_lo, ops::SegmentOp::max);
  Tensor q = rec.scratch(DType::f32, {N, 3});
  kernels::gap_normalize(rec, xyz, superpoints, r.sp_xyz, hi, neg_lo, q);

  // z = LN(Lin(ReLU(LN(Lin(q))))).
  Tensor h = rec.scratch(DType::f32, {N, C}), z = rec.scratch(DType::f32, {N, C});
  ops::gemm(rec, q, W("pts_proj1.0.weight", {C, 3}), &W("pts_proj1.0.bias", {C}), h);
  ops::layer_norm(rec, h, &W("pts_proj1.1.weight", {C}), &W("pts_proj1.1.bias", {C}), h);
  ops::unary(rec, ops::Unary::relu, h, h);
  ops::gemm(rec, h, W("pts_proj1.3.weight", {C, C}), &W("pts_proj1.3.bias", {C}), z);
  ops::layer_norm(rec, z, &W("pts_proj1.4.weight", {C}), &W("pts_proj1.4.bias", {C}), z);

  // g_s = channel-wise max of z over the superpoint.
  Tensor g = rec.scratch(DType::f32, {M, C});
  ops::segment_reduce(rec, z, superpoints, g, ops::SegmentOp::max);

  // Lin(2C→C)([z_j, g_s]) split as W[:, :C]·z_j + W[:, C:]·g_s (the g half once per superpoint).
  const Tensor& w2 = W("pts_proj2.0.weight", {C, 2 * C});
  ops::GemmArgs zpart;
  zpart.M = uint32_t(N);
  zpart.N = zpart.K = uint32_t(C);
  zpart.ldb = uint32_t(2 * C);
  ops::gemm_strided(rec, z, w2, &W("pts_proj2.0.bias", {C}), h, zpart);
  ops::GemmArgs gpart = zpart;
  gpart.M = uint32_t(M);
  gpart.b_off = uint32_t(C);
  Tensor hg = rec.scratch(DType::f32, {M, C}), hg_points = rec.scratch(DType::f32, {N, C});
  ops::gemm_strided(rec, g, w2, nullptr, hg, gpart);
  ops::gather_rows(rec, hg, superpoints, hg_points);
  ops::binary(rec, ops::Binary::add, h, hg_points, h);
  ops::layer_norm(rec, h, &W("pts_proj2.1.weight", {C}), &W("pts_proj2.1.bias", {C}), h);
  ops::unary(rec, ops::Unary::relu, h, h);

  // w = 2·sigmoid(v · h), F_S = mean(w·F_P) + g.
  Tensor weighted = rec.scratch(DType::f32, {N, C});
  kernels::gap_weights(rec, h, W("pts_proj2.3.weight", {1, C}), point_feats, r.weights, weighted);
  ops::segment_reduce(rec, weighted, superpoints, r.sp_feats, ops::SegmentOp::mean);
  ops::binary(rec, ops::Binary::add, r.sp_feats, g, r.sp_feats);
  return r;
}

}  // namespace esam::model
