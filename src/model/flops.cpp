#include "model/flops.h"

namespace esam::model {

FrameFlops frame_flops(const ModelConfig& c, const FrameStats& s) {
  FrameFlops f;
  for (const ConvRecord& r : s.convs)
    (r.stage == "adapters" ? f.adapters : f.backbone) += 2.0 * double(r.pairs) * r.cin * r.cout;
  const double N = double(s.points), M = double(s.superpoints), Q = M, P = c.point_dim(), D = c.d_model, F = c.ffn_dim,
               L = c.num_decoder_layers;
  // Pooling: per point Lin(3→P), Lin(P→P), Lin(2P→P), Lin(P→1), plus the weighted mean.
  f.pooling = 2.0 * N * (3 * P + P * P + 2 * P * P + P + P);
  // Decoder: the once-per-frame projections, the heads' mask products, the layers, the last heads. The
  // point mask head is the hidden layer [N, D + 4] (input padded to a whole texel when P % 4 == 0) and,
  // per point-level head, the queries folded through Lin2 and their product with it (query_decoder.h).
  const double DH = D + 4, point_in = double(c.point_dim() % 4 == 0 ? P + 4 : P + 3);
  const bool last_point_level = c.last_level_is("P");
  double proj = M * (P * D) + M * (P * D + D * D) * 2 + (c.any_point_level() ? N * point_in * DH : 0);
  double heads = 0;
  // A point-level last level's logits are computed only for the top-k queries (in post-processing).
  for (size_t l = 0; l < c.mask_pred_mode.size(); ++l) {
    if (c.mask_pred_mode[l] == "SP")
      heads += Q * D * M;
    else if (l + 1 < c.mask_pred_mode.size())
      heads += Q * D * DH + Q * N * DH;
  }
  double layer = Q * D * D + M * 2 * D * D + 2 * Q * M * D + Q * D * D  // cross-attention
                 + Q * 3 * D * D + 2 * Q * Q * D + Q * D * D            // self-attention
                 + 2 * Q * D * F;                                       // FFN
  double last = Q * (D * D + D * (c.num_classes + 1) + D * (c.num_sem_classes + 1));
  if (c.box_head) last += Q * (D * D + 6 * D);
  f.decoder = 2.0 * (proj + heads + L * layer + last);
  // Post-processing: soft-mask statistics and pairwise soft intersections of the top-k, the merge head.
  const double K0 = double(s.kept_candidates), K = double(s.instances);
  f.postprocess = 2.0 * (K0 * K0 * N + 2 * K0 * N + (last_point_level ? K0 * D * DH + K0 * DH * N : 0));
  if (c.merge_head) f.postprocess += 2.0 * K * (D * c.merge_hidden + c.merge_hidden * double(c.merge_dim));
  return f;
}

}  // namespace esam::model
