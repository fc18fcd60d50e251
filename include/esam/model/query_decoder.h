#pragma once
// The dual-level query decoder and its heads (spec §5, `decoder.` weights): one query per superpoint,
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
  // f32 [N, d_model] point mask features (x_pts_mask), kept when the last level is point-level so that
  // post-processing can compute the kept queries' mask rows itself (DecoderOptions::last_level_logits off).
  gpu::Tensor point_mask_feats;
};

struct DecoderOptions {
  // Compute the last level's full Q×N mask logits. Post-processing needs only the top-k rows, which it
  // computes from `point_mask_feats` and `queries` when this is off (~1/3 of the decoder's FLOPs at
  // ESAM-E size); on for the stage dumps. Off leaves mask_logits.back() empty.
  bool last_level_logits = true;
};

// sp_feats f32 [M, C] and the pooling's weights/order/starts (pool), point_feats f32 [N, C], xyz f32 [N, 3].
// Q = M queries. Results in `arena`, intermediates in the recorder's scratch; records only.
DecoderResult query_decoder(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const ModelConfig& config,
                            const PoolingResult& pool, const gpu::Tensor& point_feats, const gpu::Tensor& xyz,
                            const DecoderOptions& options = {});

}  // namespace esam::model
