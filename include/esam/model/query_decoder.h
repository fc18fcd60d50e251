#pragma once
// The dual-level query decoder and its heads (docs/inference.md §5, `decoder.` weights): one query per superpoint,
// num_decoder_layers layers of masked cross-attention → self-attention → FFN (post-norm), a prediction
// head before the first and after every layer.
#include <vector>

#include "esam/gpu/recorder.h"
#include "esam/model/config.h"
#include "esam/model/pooling.h"
#include "esam/model/weights.h"

namespace esam::model {

struct DecoderResult {
  // Mask logits of each head level l = 0..num_decoder_layers: f32 [Q, M] where mask_pred_mode[l] is "SP",
  // [Q, N] where it is "P". The last level is the instance mask of post-processing.
  std::vector<gpu::Tensor> mask_logits;
  gpu::Tensor cls;      // f32 [Q, num_classes + 1] (last level)
  gpu::Tensor boxes;    // f32 [Q, 6] raw box head output (centre offset, log sizes); empty without a box head
  gpu::Tensor sem;      // f32 [Q, num_sem_classes + 1]
  gpu::Tensor queries;  // f32 [Q, d_model]: out_norm of the last queries (the merge head's input)
  // Point-level mask head (x_pts_mask = Lin2(ReLU(Lin1([xyz, F_P])))), kept when the last level is
  // point-level so that post-processing can compute the kept queries' rows (point_mask_logits). It holds
  // the hidden layer with a ones column, f32 [N, d_model + 4] = [ReLU(Lin1(.)), 1, 0, 0, 0]: the second
  // linear is folded into the queries instead of being applied to every point (see point_mask_logits).
  gpu::Tensor point_hidden;
};

// Point-level mask logits of queries f32 [Q, d_model] against dec.point_hidden: logits f32 [Q, N] =
// q · Lin2(h)ᵀ, computed as (q · W2, q · b2) · [h, 1]ᵀ — the same sum in another order, which saves the
// N × d × d product of Lin2 (a large share of an ESAM-E frame's FLOPs). Records only.
void point_mask_logits(gpu::Recorder& rec, const Weights& weights, const ModelConfig& config, const DecoderResult& dec,
                       const gpu::Tensor& queries, const gpu::Tensor& logits);

struct DecoderOptions {
  // Compute the last level's full Q×N mask logits. Post-processing needs only the top-k rows, which it
  // computes from `point_hidden` and `queries` when this is off (~1/3 of the decoder's FLOPs at
  // ESAM-E size); on for the stage dumps. Off leaves mask_logits.back() empty.
  bool last_level_logits = true;
};

// sp_feats f32 [M, C] and the pooling's weights/order/starts (pool), point_feats f32 [N, C], xyz f32 [N, 3].
// Q = M queries. Results in `arena`, intermediates in the recorder's scratch; records only.
DecoderResult query_decoder(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const ModelConfig& config,
                            const PoolingResult& pool, const gpu::Tensor& point_feats, const gpu::Tensor& xyz,
                            const DecoderOptions& options = {});

}  // namespace esam::model
