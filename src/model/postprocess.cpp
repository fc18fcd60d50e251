// Per-frame post-processing (docs/inference.md §6): device statistics, host matrix NMS and thresholds.
#include "esam/model/postprocess.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/model/merge_head.h"
#include "esam/ops/gather.h"
#include "esam/ops/gemm.h"
#include "esam/ops/softmax.h"
#include "model/decoder_kernels.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

namespace {

// Indices sorted by descending value, ties by ascending index; NaN sorts as −∞ (a strict weak order even
// for non-finite inputs).
std::vector<int32_t> sort_descending(const std::vector<float>& v) {
  auto key = [&](int32_t i) { return std::isnan(v[size_t(i)]) ? -INFINITY : v[size_t(i)]; };
  std::vector<int32_t> idx(v.size());
  std::iota(idx.begin(), idx.end(), 0);
  std::stable_sort(idx.begin(), idx.end(), [&](int32_t a, int32_t b) { return key(a) > key(b); });
  return idx;
}

template <class T>
std::vector<T> fetch(gpu::Context& ctx, const Tensor& t) {
  std::vector<T> v(size_t(t.numel()));
  if (!v.empty()) ctx.download(t, v.data(), v.size() * sizeof(T));
  return v;
}

}  // namespace

NmsResult matrix_nms_linear(const std::vector<float>& scores, const std::vector<int32_t>& labels,
                            const std::vector<float>& areas, const std::vector<float>& inter) {
  const size_t K = scores.size();
  require(labels.size() == K && areas.size() == K && inter.size() == K * K, "matrix_nms_linear",
          "scores, labels, areas and inter (K×K) must agree on K = " + std::to_string(K));
  const std::vector<int32_t> first = sort_descending(scores);
  // iou[a][b] over the sorted candidates, upper triangle, same label only.
  std::vector<float> iou(K * K, 0.f), comp(K, 0.f);
  for (size_t a = 0; a < K; ++a)
    for (size_t b = a + 1; b < K; ++b) {
      const size_t ia = size_t(first[a]), ib = size_t(first[b]);
      if (labels[ia] != labels[ib]) continue;
      const float I = inter[ia * K + ib];
      iou[a * K + b] = I / (areas[ib] + areas[ia] - I);
    }
  for (size_t b = 0; b < K; ++b)
    for (size_t a = 0; a < b; ++a) comp[b] = std::max(comp[b], iou[a * K + b]);
  NmsResult r;
  std::vector<float> decayed(K);
  for (size_t b = 0; b < K; ++b) {
    float decay = INFINITY;
    for (size_t a = 0; a < K; ++a) {
      const float den = 1.f - comp[a];
      if (!(den > 0.f)) continue;  // duplicate mask above a: the reference divides by zero here
      decay = std::min(decay, (1.f - iou[a * K + b]) / den);
    }
    decayed[b] = scores[size_t(first[b])] * decay;
  }
  for (int32_t i : sort_descending(decayed)) {
    r.order.push_back(first[size_t(i)]);
    r.scores.push_back(decayed[size_t(i)]);
  }
  return r;
}

FrameInstances postprocess(gpu::Recorder& rec, const Weights& weights, const ModelConfig& cfg, const DecoderResult& dec,
                           const PoolingResult& pool) {
  const char* where = "postprocess";
  auto& ctx = rec.context();
  require(!dec.mask_logits.empty(), where, "the decoder result has no mask levels");
  const Tensor& logits = dec.mask_logits.back();
  const int64_t Q = dec.cls.shape.at(0), N = pool.weights.numel(), classes = cfg.num_classes;
  const bool full = logits.view.valid();  // else: only the kept rows, from the point mask features
  // A superpoint-level last level: each point takes its superpoint's logit, then all goes on as for "P".
  const bool sp_level = cfg.last_level_is("SP");
  const int64_t M = pool.sp_start.numel() - 1;
  if (sp_level)
    require(full && logits.shape == gpu::Shape{Q, M} && pool.superpoints.numel() == N, where,
            "the last mask level is superpoint-level: logits must be [Q, M] = [" + std::to_string(Q) + ", " +
                std::to_string(M) + "] with the points' superpoint ids, got " + logits.describe());
  else
    require(
        full ? logits.shape == gpu::Shape{Q, N} : dec.point_hidden.shape.size() == 2 && dec.point_hidden.shape[0] == N,
        where,
        "the last mask level must be point-level: logits [Q, N] = [" + std::to_string(Q) + ", " + std::to_string(N) +
            "] or point mask features [N, d], got " + (full ? logits.describe() : dec.point_hidden.describe()));
  require(dec.cls.shape == gpu::Shape{Q, classes + 1}, where,
          "cls must be [Q, num_classes + 1], got " + dec.cls.describe());
  const int64_t K0 = std::min<int64_t>(cfg.topk_insts, Q * classes);

  FrameInstances out;
  out.num_points = int32_t(N);
  out.query_dim = int32_t(dec.queries.shape.at(1));
  out.merge_dim = cfg.merge_head ? cfg.merge_dim : 0;
  if (K0 <= 0) return out;

  // Device: class probabilities, top-k, the kept masks' statistics, soft intersections, merge features.
  auto& scratch = rec.scratch_arena();
  Tensor probs = scratch.tensor(DType::f32, dec.cls.shape);
  ops::softmax_rows(rec, dec.cls, nullptr, probs);
  Tensor pair = scratch.tensor(DType::i32, {K0}), query = scratch.tensor(DType::i32, {K0});
  Tensor score = scratch.tensor(DType::f32, {K0});
  kernels::topk_rank(rec, probs, uint32_t(classes), uint32_t(K0), pair, query, score);
  Tensor kept_logits = scratch.tensor(DType::f32, {K0, N});
  Tensor kept_queries = scratch.tensor(DType::f32, {K0, dec.queries.shape[1]});
  ops::gather_rows(rec, dec.queries, query, kept_queries);
  if (sp_level) {
    Tensor kept_sp = scratch.tensor(DType::f32, {K0, M});
    ops::gather_rows(rec, logits, query, kept_sp);
    kernels::superpoint_columns(rec, kept_sp, pool.superpoints, kept_logits);
  } else if (full) {
    ops::gather_rows(rec, logits, query, kept_logits);
  } else {  // the same GEMM rows the decoder would have computed for these queries
    point_mask_logits(rec, weights, cfg, dec, kept_queries, kept_logits);
  }
  Tensor prob = scratch.tensor(DType::f32, {K0, N}), binary = scratch.tensor(DType::u32, {K0, N});
  Tensor stats = scratch.tensor(DType::f32, {K0, 4}), inter = scratch.tensor(DType::f32, {K0, K0});
  kernels::instance_mask_stats(rec, kept_logits, cfg.sp_score_thr, prob, binary, stats);
  kernels::soft_intersections(rec, prob, inter);
  Tensor merge;
  if (cfg.merge_head) merge = merge_head(rec, scratch, weights, kept_queries);
  Tensor boxes;
  if (cfg.box_head) {
    boxes = scratch.tensor(DType::f32, {K0, 6});
    ops::gather_rows(rec, dec.boxes, query, boxes);
  }
  Tensor centres = scratch.tensor(DType::f32, {K0, 3});
  ops::gather_rows(rec, pool.sp_xyz, query, centres);
  rec.run();

  const auto h_pair = fetch<int32_t>(ctx, pair);
  auto h_score = fetch<float>(ctx, score);
  const auto h_stats = fetch<float>(ctx, stats);
  const auto h_inter = fetch<float>(ctx, inter);

  // Host: mask-quality rescoring, matrix NMS, thresholds.
  std::vector<int32_t> labels(static_cast<size_t>(K0));
  std::vector<float> areas(static_cast<size_t>(K0));
  for (size_t i = 0; i < size_t(K0); ++i) {
    labels[i] = int32_t(h_pair[i] % classes);
    const float* s = &h_stats[4 * i];
    h_score[i] *= s[0] / (s[1] + 1e-6f);
    areas[i] = s[2];
  }
  const NmsResult nms = matrix_nms_linear(h_score, labels, areas, h_inter);
  std::vector<int32_t> keep;
  for (size_t r = 0; r < nms.order.size(); ++r) {
    const size_t i = size_t(nms.order[r]);
    if (nms.scores[r] > cfg.inst_score_thr && h_stats[4 * i + 3] > float(cfg.npoint_thr)) keep.push_back(int32_t(r));
  }
  if (keep.empty()) return out;

  const auto h_binary = fetch<uint32_t>(ctx, binary);
  const auto h_queries = fetch<float>(ctx, kept_queries);
  const auto h_merge = cfg.merge_head ? fetch<float>(ctx, merge) : std::vector<float>{};
  const auto h_boxes = cfg.box_head ? fetch<float>(ctx, boxes) : std::vector<float>{};
  const auto h_centres = fetch<float>(ctx, centres);
  const size_t d = size_t(out.query_dim), D = size_t(out.merge_dim);
  for (int32_t r : keep) {
    const size_t i = size_t(nms.order[size_t(r)]);
    out.scores.push_back(nms.scores[size_t(r)]);
    out.labels.push_back(labels[i]);
    for (size_t j = 0; j < size_t(N); ++j) out.masks.push_back(uint8_t(h_binary[i * size_t(N) + j]));
    out.queries.insert(out.queries.end(), h_queries.begin() + long(i * d), h_queries.begin() + long((i + 1) * d));
    if (D)
      out.merge_features.insert(out.merge_features.end(), h_merge.begin() + long(i * D),
                                h_merge.begin() + long((i + 1) * D));
    float corners[6] = {0, 0, 0, 0, 0, 0};
    if (cfg.box_head)
      for (int a = 0; a < 3; ++a) {  // centre = superpoint mean + offset, size = exp(log size)
        const float centre = h_centres[3 * i + size_t(a)] + h_boxes[6 * i + size_t(a)];
        const float size = std::exp(h_boxes[6 * i + 3 + size_t(a)]);
        corners[a] = centre - size / 2.f;
        corners[3 + a] = centre + size / 2.f;
      }
    out.boxes.insert(out.boxes.end(), corners, corners + 6);
  }
  return out;
}

}  // namespace esam::model
