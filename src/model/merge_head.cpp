// Merge head (docs/inference.md §7.1): two linears with LayerNorm or folded BatchNorm, ReLU, then L2 normalisation.
#include "esam/model/merge_head.h"

#include <cmath>
#include <string>
#include <vector>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gemm.h"
#include "esam/ops/layernorm.h"
#include "model/decoder_kernels.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

namespace {

// In place: LayerNorm (eps 1e-5, affine) or eval-mode BatchNorm1d folded into a per-channel affine
// (scale = γ / √(var + eps), shift = β − mean · scale, folded in double).
void normalize(gpu::Recorder& rec, const Weights& w, const std::string& key, int64_t C, const Tensor& x) {
  auto& ctx = rec.context();
  if (w.config().merge_norm == MergeNorm::layer) {
    ops::layer_norm(rec, x, &w.device(ctx, key + ".weight", {C}), &w.device(ctx, key + ".bias", {C}), x);
    return;
  }
  const auto& g = w.host(key + ".weight", {C}).data;
  const auto& b = w.host(key + ".bias", {C}).data;
  const auto& mean = w.host(key + ".running_mean", {C}).data;
  const auto& var = w.host(key + ".running_var", {C}).data;
  std::vector<float> scale(static_cast<size_t>(C)), shift(static_cast<size_t>(C));
  for (size_t c = 0; c < size_t(C); ++c) {
    const double s = double(g[c]) / std::sqrt(double(var[c]) + 1e-5);
    scale[c] = float(s);
    shift[c] = float(double(b[c]) - double(mean[c]) * s);
  }
  ops::channel_affine(rec, x, &w.device_derived(ctx, key + "#bn_scale", {C}, scale),
                      &w.device_derived(ctx, key + "#bn_shift", {C}, shift), x);
}

}  // namespace

Tensor merge_head(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const Tensor& queries) {
  const char* where = "merge_head";
  const auto& cfg = weights.config();
  require(cfg.merge_head, where, "this model (" + cfg.variant + ") has no merge head");
  const int64_t d = cfg.d_model, H = cfg.merge_hidden, D = cfg.merge_dim;
  require(queries.dtype == DType::f32 && queries.shape.size() == 2 && queries.shape[1] == d, where,
          "queries must be f32 [K, " + std::to_string(d) + "], got " + queries.describe());
  const int64_t K = queries.shape[0];
  Tensor out = arena.tensor(DType::f32, {K, D});
  if (K == 0) return out;
  auto& ctx = rec.context();
  auto W = [&](const std::string& key, gpu::Shape s) -> const Tensor& {
    return weights.device(ctx, "merge_head." + key, s);
  };
  Tensor h = rec.scratch(DType::f32, {K, H}), f = rec.scratch(DType::f32, {K, D});
  ops::gemm(rec, queries, W("net.0.weight", {H, d}), &W("net.0.bias", {H}), h);
  normalize(rec, weights, "merge_head.net.1", H, h);
  ops::unary(rec, ops::Unary::relu, h, h);
  ops::gemm(rec, h, W("net.3.weight", {D, H}), &W("net.3.bias", {D}), f);
  normalize(rec, weights, "merge_head.net.4", D, f);
  kernels::l2_normalize_rows(rec, f, out);
  return out;
}

}  // namespace esam::model
