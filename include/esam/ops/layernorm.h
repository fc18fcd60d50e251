#pragma once
// LayerNorm over the last dim of an f32 tensor [..., C], as torch.nn.functional.layer_norm.
#include "esam/gpu/recorder.h"

namespace esam::ops {

// out[r, c] = (x[r, c] − mean_r) / sqrt(var_r + eps) · gamma[c] + beta[c], with the biased variance
// computed from the squared deviations (two passes, for accuracy). gamma and beta (C elements each) are
// optional: null means 1 and 0. out has the shape of x and may be x itself (in place).
void layer_norm(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor* gamma, const gpu::Tensor* beta,
                const gpu::Tensor& out, float eps = 1e-5f);

}  // namespace esam::ops
