#pragma once
// Naive CPU references (double precision, written from docs/inference.md §4–§7.1) for the pooling, the query decoder,
// the post-processing and the merge head, plus random weights in the official key layout for tests.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "esam/model/config.h"
#include "esam/model/weights.h"

namespace esam::ref {

// splitmix64: a tiny deterministic generator (same seed → same numbers on every platform).
struct SplitMix64 {
  uint64_t state;
  explicit SplitMix64(uint64_t seed) : state(seed) {}
  uint64_t next();
  double uniform(double lo, double hi);  // [lo, hi)
};

// A small config of the ESAM family: point dim C, d_model d (heads h), FFN f, merge hidden/dim.
model::ModelConfig tiny_decoder_config(int32_t C = 16, int32_t d = 32, int32_t heads = 4, int32_t ffn = 64,
                                       model::MergeNorm norm = model::MergeNorm::layer);
// Random `pool.`, `decoder.` and `merge_head.` tensors with the official keys and shapes (docs/inference.md §10) for
// cfg: linear weights U(±1/√in), biases U(±0.1), norm weights U(0.8, 1.2); BatchNorm statistics non-trivial.
std::map<std::string, model::HostTensor> random_decoder_tensors(const model::ModelConfig& cfg, uint64_t seed);

struct PoolRef {
  std::vector<double> sp_feats, sp_xyz, weights;  // [M, C], [M, 3], [N]
};
PoolRef geo_pool(const model::Weights& w, const std::vector<float>& feats, const std::vector<float>& xyz,
                 const std::vector<int32_t>& ids, int32_t M);

// Attention masks from logits (1 = blocked) with the row-unblock rule (docs/inference.md §5.2), and the
// mask pooling (§5.4).
std::vector<uint8_t> block_mask(const std::vector<double>& logits, size_t rows, size_t cols);
std::vector<double> pool_block_score(const std::vector<uint8_t>& blocked, size_t Q, size_t N,
                                     const std::vector<double>& w, const std::vector<int32_t>& ids, size_t M);
std::vector<uint8_t> pool_block_mask(const std::vector<double>& score, size_t Q, size_t M);

// Attention core on already projected q [rows, h·d], k, v [keys, h·d]; mask [rows, keys] (1 = blocked) or
// null; a fully blocked row gives zeros.
std::vector<double> attention_core(const std::vector<double>& q, const std::vector<double>& k,
                                   const std::vector<double>& v, size_t rows, size_t keys, size_t heads, size_t hd,
                                   const std::vector<uint8_t>* mask);

struct DecoderRef {
  std::vector<std::vector<double>> mask_logits;
  std::vector<double> cls, boxes, sem, queries;
};
// sp_feats [M, C], gap weights [N], point feats [N, C], xyz [N, 3], ids [N].
DecoderRef query_decoder(const model::Weights& w, const model::ModelConfig& cfg, const std::vector<double>& sp_feats,
                         const std::vector<double>& gap_weights, const std::vector<float>& point_feats,
                         const std::vector<float>& xyz, const std::vector<int32_t>& ids, int32_t M);

std::vector<double> merge_head(const model::Weights& w, const std::vector<double>& queries, size_t K);

// mmdet mask_matrix_nms, linear kernel, written as its matrix form: returns (original index, decayed score)
// in output order.
std::vector<std::pair<int32_t, double>> matrix_nms(const std::vector<double>& scores,
                                                   const std::vector<int32_t>& labels, const std::vector<double>& areas,
                                                   const std::vector<double>& inter);

struct InstanceRef {
  int32_t query = 0, label = 0;
  double score = 0;
  std::vector<uint8_t> mask;  // N
  std::vector<double> box;    // 6 corners
  std::vector<double> merge;  // merge_dim
};
// docs/inference.md §6 from the decoder's outputs: cls [Q, classes + 1], final logits [Q, N], raw boxes [Q, 6], sp_xyz
// [Q, 3], queries [Q, d].
std::vector<InstanceRef> postprocess(const model::Weights& w, const model::ModelConfig& cfg,
                                     const std::vector<double>& cls, const std::vector<double>& logits,
                                     const std::vector<double>& boxes, const std::vector<double>& sp_xyz,
                                     const std::vector<double>& queries, size_t Q, size_t N);

}  // namespace esam::ref
