#pragma once
// The merge head (docs/inference.md §7.1, `merge_head.` weights): f = L2-normalise(N2(Lin(ReLU(N1(Lin(Qn)))))) with N1,
// N2 LayerNorm (ESAM-E) or eval-mode BatchNorm1d (ESAM), as config().merge_norm says.
#include "esam/gpu/recorder.h"
#include "esam/model/weights.h"

namespace esam::model {

// queries f32 [K, d_model] → f32 [K, merge_dim] of unit length (x / max(‖x‖, 1e-12)), allocated in `arena`.
// Records only. K = 0 gives an empty tensor.
gpu::Tensor merge_head(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const gpu::Tensor& queries);

}  // namespace esam::model
