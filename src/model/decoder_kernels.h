#pragma once
// The decoder's own kernels (shaders/gap_*.comp, attention_block_mask, pool_block_*, segment_starts,
// masked_attention, topk_rank, instance_mask_stats, l2_normalize_rows): shape checks and dispatch.
// Everything else the pooling, decoder and post-processing need comes from esam/ops.
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::model::kernels {

// q_j = (xyz_j − mean[s]) / (max_axis(max[s] + negmin[s]) + 0.01), s = ids[j] (docs/inference.md §4).
// xyz f32 [N, 3], ids i32 [N] in [0, M), mean/max/negmin f32 [M, 3] (negmin = segment max of −xyz), out f32 [N, 3].
void gap_normalize(gpu::Recorder& rec, const gpu::Tensor& xyz, const gpu::Tensor& ids, const gpu::Tensor& mean,
                   const gpu::Tensor& max, const gpu::Tensor& negmin, const gpu::Tensor& out);

// w_j = 2·sigmoid(v · hidden_j), weighted[j, :] = w_j · feats[j, :] (docs/inference.md §4).
// hidden f32 [N, Ch], v f32 [Ch] (or [1, Ch]), feats f32 [N, C], w f32 [N], weighted f32 [N, C].
void gap_weights(gpu::Recorder& rec, const gpu::Tensor& hidden, const gpu::Tensor& v, const gpu::Tensor& feats,
                 const gpu::Tensor& w, const gpu::Tensor& weighted);

// out[j] = [x, y, z, 0, feats[j]] for xyz f32 [N, 3] and feats f32 [N, C] with C % 4 == 0; out f32 [N, C + 4].
void point_mask_input(gpu::Recorder& rec, const gpu::Tensor& xyz, const gpu::Tensor& feats, const gpu::Tensor& out);

// out[q, j] = sp_logits[q, superpoints[j]]: superpoint-level mask logits f32 [Q, M] to points, out f32 [Q, N], for
// superpoints i32 [N] with ids in [0, M) (a last mask level of mode "SP").
void superpoint_columns(gpu::Recorder& rec, const gpu::Tensor& sp_logits, const gpu::Tensor& superpoints,
                        const gpu::Tensor& out);

// blocked[r, c] = sigmoid(logits[r, c]) < 0.5 as u32 0/1, a fully blocked row unblocked entirely
// (docs/inference.md §5.2).
void attention_block_mask(gpu::Recorder& rec, const gpu::Tensor& logits, const gpu::Tensor& blocked);

// start[s] = first position of id s in the ascending `sorted` ids (u32 [n]), start[S] = n; out i32 [S + 1].
// Every id 0..S−1 must occur (the caller guarantees contiguous superpoint ids).
void segment_starts(gpu::Recorder& rec, const gpu::Tensor& sorted, uint32_t S, const gpu::Tensor& start);

// score[q, s] = mean over the points j of superpoint s of B[q, j] · w[j] (docs/inference.md §5.4), with B the
// point-level attention mask of logits f32 [Q, N] (sigmoid < 0.5, fully blocked rows unblocked — detected from
// row_max f32 [Q], the rows' maxima). w f32 [N], order i32 [N] (points sorted by superpoint), start i32 [M + 1],
// score f32 [Q, M].
void pool_block_score(gpu::Recorder& rec, const gpu::Tensor& logits, const gpu::Tensor& row_max, const gpu::Tensor& w,
                      const gpu::Tensor& order, const gpu::Tensor& start, const gpu::Tensor& score);

// blocked[q, s] = score[q, s] > 0.5 except entries equal to their row minimum (docs/inference.md §5.4); u32 [Q, M].
void pool_block_mask(gpu::Recorder& rec, const gpu::Tensor& score, const gpu::Tensor& blocked);

// A matrix of rows inside a larger f32 tensor: element (r, c) at offset + r · stride + c (in floats).
struct RowsView {
  const gpu::Tensor* tensor = nullptr;
  uint32_t offset = 0, stride = 0;
};

// Multi-head attention core (docs/inference.md §5.3): out[i, h·d + c] = Σ_k softmax_k(q_ih · k_kh / √d, blocked → −∞)
// v_kh[c] for `rows` queries and `keys` keys; q, k, v hold heads·d columns each. mask: u32 [rows, keys] (nonzero =
// blocked) or null. A fully blocked row gives zeros. d must be a multiple of 4 and at most 64, and the
// views' offsets and strides multiples of 4. out f32 [rows, heads·d]. query_block: query rows per invocation
// (1..4; 0 = the default, 4, or ESAM_ATTENTION_QB) — the results do not depend on it.
void masked_attention(gpu::Recorder& rec, RowsView q, RowsView k, RowsView v, uint32_t rows, uint32_t keys,
                      uint32_t heads, uint32_t head_dim, const gpu::Tensor* mask, const gpu::Tensor& out,
                      uint32_t query_block = 0);

// The k best candidates (flattened (query, class) pairs over the first `classes` columns of probs f32 [Q, C]),
// sorted by descending score, ties by ascending index. Outputs pair, query (i32 [k]) and score (f32 [k]);
// k must not exceed Q · classes.
void topk_rank(gpu::Recorder& rec, const gpu::Tensor& probs, uint32_t classes, uint32_t k, const gpu::Tensor& pair,
               const gpu::Tensor& query, const gpu::Tensor& score);

// Per mask row of logits f32 [K, N]: prob = sigmoid, binary = prob > thr (u32 0/1), and
// stats f32 [K, 4] = (Σ prob·[logit > 0], Σ [logit > 0], Σ prob, Σ binary) (docs/inference.md §6).
void instance_mask_stats(gpu::Recorder& rec, const gpu::Tensor& logits, float thr, const gpu::Tensor& prob,
                         const gpu::Tensor& binary, const gpu::Tensor& stats);

// inter[a, b] = Σ_j prob[a, j] · prob[b, j], Kahan-compensated; prob f32 [K, N], inter f32 [K, K]
// (docs/inference.md §6).
void soft_intersections(gpu::Recorder& rec, const gpu::Tensor& prob, const gpu::Tensor& inter);

// out = x / max(‖x‖₂, eps) per row; f32 [R, C] both.
void l2_normalize_rows(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor& out, float eps = 1e-12f);

}  // namespace esam::model::kernels
