#pragma once
// Sparse convolution over a kernel map (MinkowskiEngine semantics, docs/inference.md §3.2):
//   out[o] = epilogue( Σ_k in[map.neighbors[o][k]] · W[k] ),  absent neighbours (-1) contribute nothing,
// with a fused epilogue applied in the order  affine (scale, shift) → + residual → ReLU.
#include <vector>

#include "esam/gpu/recorder.h"
#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// Each pointer is optional. scale/shift: f32 [Cout] (both or neither; eval-mode BatchNorm folded by
// fold_batchnorm), residual: f32 [n_out, Cout].
struct ConvEpilogue {
  const gpu::Tensor* scale = nullptr;
  const gpu::Tensor* shift = nullptr;
  const gpu::Tensor* residual = nullptr;
  bool relu = false;
};

// in_feats f32 [n_in, Cin]; weight f32 [K³, Cin, Cout] exactly as MinkowskiEngine stores it, or [Cin, Cout]
// for an identity map (1×1); out_feats f32 [n_out, Cout], fully overwritten. Deterministic: each output row
// is summed by one invocation in ascending k. Cin, Cout ≥ 1 (any value; multiples of 4 are fastest).
void sparse_conv(gpu::Recorder& rec, const gpu::Tensor& in_feats, const KernelMap& map, const gpu::Tensor& weight,
                 const gpu::Tensor& out_feats, const ConvEpilogue& epi = {});

// Eval-mode BatchNorm y = (x - mean) / sqrt(var + eps) · gamma + beta as y = x · scale + shift (host side,
// computed in double and rounded once).
struct FoldedBatchNorm {
  std::vector<float> scale, shift;
};
FoldedBatchNorm fold_batchnorm(const std::vector<float>& gamma, const std::vector<float>& beta,
                               const std::vector<float>& running_mean, const std::vector<float>& running_var,
                               float eps = 1e-5f);

}  // namespace esam::sparse
