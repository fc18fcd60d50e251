#include "ref/decoder_ref.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace esam::ref {

using model::HostTensor;
using model::ModelConfig;
using model::Weights;
using Vec = std::vector<double>;

uint64_t SplitMix64::next() {
  uint64_t z = (state += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double SplitMix64::uniform(double lo, double hi) { return lo + (hi - lo) * double(next() >> 11) * 0x1.0p-53; }

ModelConfig tiny_decoder_config(int32_t C, int32_t d, int32_t heads, int32_t ffn, model::MergeNorm norm) {
  ModelConfig c;
  c.variant = "tiny";
  c.planes[7] = C;
  c.d_model = d;
  c.num_heads = heads;
  c.ffn_dim = ffn;
  c.num_sem_classes = 20;
  c.merge_hidden = 2 * d;
  c.merge_dim = d;
  c.merge_norm = norm;
  return c;
}

std::map<std::string, HostTensor> random_decoder_tensors(const ModelConfig& cfg, uint64_t seed) {
  SplitMix64 rng(seed);
  std::map<std::string, HostTensor> t;
  auto put = [&](const std::string& key, std::vector<int64_t> shape, double lo, double hi) {
    HostTensor h;
    h.shape = shape;
    int64_t n = 1;
    for (auto s : shape) n *= s;
    for (int64_t i = 0; i < n; ++i) h.data.push_back(float(rng.uniform(lo, hi)));
    t[key] = h;
  };
  auto linear = [&](const std::string& key, int64_t in, int64_t out, bool bias = true) {
    const double a = 1.0 / std::sqrt(double(in));
    put(key + ".weight", {out, in}, -a, a);
    if (bias) put(key + ".bias", {out}, -0.1, 0.1);
  };
  auto norm = [&](const std::string& key, int64_t C) {
    put(key + ".weight", {C}, 0.8, 1.2);
    put(key + ".bias", {C}, -0.1, 0.1);
  };
  auto batch_norm = [&](const std::string& key, int64_t C) {
    norm(key, C);
    put(key + ".running_mean", {C}, -0.5, 0.5);
    put(key + ".running_var", {C}, 0.5, 2.0);
    put(key + ".num_batches_tracked", {}, 100, 100);
  };
  const int64_t C = cfg.point_dim(), d = cfg.d_model;
  linear("pool.pts_proj1.0", 3, C);
  norm("pool.pts_proj1.1", C);
  linear("pool.pts_proj1.3", C, C);
  norm("pool.pts_proj1.4", C);
  linear("pool.pts_proj2.0", 2 * C, C);
  norm("pool.pts_proj2.1", C);
  linear("pool.pts_proj2.3", C, 1, false);
  const std::string D = "decoder.";
  linear(D + "input_proj.0", C, d);
  norm(D + "input_proj.1", d);
  linear(D + "query_proj.0", C, d);
  linear(D + "query_proj.2", d, d);
  for (int l = 0; l < cfg.num_decoder_layers; ++l) {
    const std::string li = std::to_string(l);
    for (const std::string kind : {"cross_attn_layers.", "self_attn_layers."}) {
      const std::string p = D + kind + li;
      const double a = 1.0 / std::sqrt(double(d));
      put(p + ".attn.in_proj_weight", {3 * d, d}, -a, a);
      put(p + ".attn.in_proj_bias", {3 * d}, -0.1, 0.1);
      linear(p + ".attn.out_proj", d, d);
      norm(p + ".norm", d);
    }
    linear(D + "ffn_layers." + li + ".net.0", d, cfg.ffn_dim);
    linear(D + "ffn_layers." + li + ".net.3", cfg.ffn_dim, d);
    norm(D + "ffn_layers." + li + ".norm", d);
  }
  norm(D + "out_norm", d);
  linear(D + "out_cls.0", d, d);
  linear(D + "out_cls.2", d, cfg.num_classes + 1);
  linear(D + "x_mask.0", C, d);
  linear(D + "x_mask.2", d, d);
  linear(D + "x_pts_mask.0", C + 3, d);
  linear(D + "x_pts_mask.2", d, d);
  linear(D + "out_reg.0", d, d);
  linear(D + "out_reg.2", d, 6);
  linear(D + "out_sem", d, cfg.num_sem_classes + 1);
  linear("merge_head.net.0", d, cfg.merge_hidden);
  linear("merge_head.net.3", cfg.merge_hidden, cfg.merge_dim);
  if (cfg.merge_norm == model::MergeNorm::layer) {
    norm("merge_head.net.1", cfg.merge_hidden);
    norm("merge_head.net.4", cfg.merge_dim);
  } else {
    batch_norm("merge_head.net.1", cfg.merge_hidden);
    batch_norm("merge_head.net.4", cfg.merge_dim);
  }
  return t;
}

namespace {

const std::vector<float>& P(const Weights& w, const std::string& key) { return w.host(key).data; }

// y[r] = W x[r] + b, W [out, in] (PyTorch layout); `bias` false for bias-free layers.
Vec linear(const Weights& w, const std::string& key, const Vec& x, size_t rows, size_t in, size_t out,
           bool bias = true) {
  const auto& W = P(w, key + ".weight");
  const std::vector<float>* b = bias ? &P(w, key + ".bias") : nullptr;
  Vec y(rows * out);
  for (size_t r = 0; r < rows; ++r)
    for (size_t o = 0; o < out; ++o) {
      double s = b ? double((*b)[o]) : 0.0;
      for (size_t i = 0; i < in; ++i) s += double(W[o * in + i]) * x[r * in + i];
      y[r * out + o] = s;
    }
  return y;
}

void layer_norm(const Weights& w, const std::string& key, Vec& x, size_t rows, size_t C) {
  const auto& g = P(w, key + ".weight");
  const auto& b = P(w, key + ".bias");
  for (size_t r = 0; r < rows; ++r) {
    double mean = 0, var = 0;
    for (size_t c = 0; c < C; ++c) mean += x[r * C + c];
    mean /= double(C);
    for (size_t c = 0; c < C; ++c) var += (x[r * C + c] - mean) * (x[r * C + c] - mean);
    var /= double(C);
    for (size_t c = 0; c < C; ++c) x[r * C + c] = (x[r * C + c] - mean) / std::sqrt(var + 1e-5) * g[c] + b[c];
  }
}

void relu(Vec& x) {
  for (auto& v : x) v = std::max(v, 0.0);
}
double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

Vec to_double(const std::vector<float>& v) { return Vec(v.begin(), v.end()); }

// Lin(ReLU(Lin(x))).
Vec mlp2(const Weights& w, const std::string& a, const std::string& b, const Vec& x, size_t rows, size_t in,
         size_t hidden, size_t out) {
  Vec h = linear(w, a, x, rows, in, hidden);
  relu(h);
  return linear(w, b, h, rows, hidden, out);
}

// Full nn.MultiheadAttention: packed in-projection, core, out-projection.
Vec mha(const Weights& w, const std::string& p, const Vec& x, size_t rows, const Vec& kv, size_t keys, size_t d,
        size_t heads, const std::vector<uint8_t>* mask) {
  const auto& W = P(w, p + ".in_proj_weight");
  const auto& B = P(w, p + ".in_proj_bias");
  auto project = [&](const Vec& in, size_t n, size_t part) {
    Vec y(n * d);
    for (size_t r = 0; r < n; ++r)
      for (size_t o = 0; o < d; ++o) {
        double s = B[part * d + o];
        for (size_t i = 0; i < d; ++i) s += double(W[(part * d + o) * d + i]) * in[r * d + i];
        y[r * d + o] = s;
      }
    return y;
  };
  const Vec att = attention_core(project(x, rows, 0), project(kv, keys, 1), project(kv, keys, 2), rows, keys, heads,
                                 d / heads, mask);
  return linear(w, p + ".out_proj", att, rows, d, d);
}

void add_norm(const Weights& w, const std::string& key, Vec& x, const Vec& delta, size_t rows, size_t d) {
  for (size_t i = 0; i < x.size(); ++i) x[i] += delta[i];
  layer_norm(w, key, x, rows, d);
}

}  // namespace

PoolRef geo_pool(const Weights& w, const std::vector<float>& feats, const std::vector<float>& xyz,
                 const std::vector<int32_t>& ids, int32_t Mi) {
  const size_t N = ids.size(), M = size_t(Mi), C = feats.size() / N;
  PoolRef r;
  r.sp_xyz.assign(M * 3, 0.0);
  std::vector<double> count(M, 0), diam(M, 0);
  Vec lo(M * 3, INFINITY), hi(M * 3, -INFINITY);
  for (size_t j = 0; j < N; ++j) {
    const size_t s = size_t(ids[j]);
    count[s] += 1;
    for (size_t a = 0; a < 3; ++a) {
      r.sp_xyz[s * 3 + a] += xyz[j * 3 + a];
      lo[s * 3 + a] = std::min(lo[s * 3 + a], double(xyz[j * 3 + a]));
      hi[s * 3 + a] = std::max(hi[s * 3 + a], double(xyz[j * 3 + a]));
    }
  }
  for (size_t s = 0; s < M; ++s)
    for (size_t a = 0; a < 3; ++a) {
      r.sp_xyz[s * 3 + a] /= count[s];
      diam[s] = std::max(diam[s], hi[s * 3 + a] - lo[s * 3 + a]);
    }
  Vec q(N * 3);
  for (size_t j = 0; j < N; ++j) {
    const size_t s = size_t(ids[j]);
    for (size_t a = 0; a < 3; ++a) q[j * 3 + a] = (xyz[j * 3 + a] - r.sp_xyz[s * 3 + a]) / (diam[s] + 0.01);
  }
  Vec z = linear(w, "pool.pts_proj1.0", q, N, 3, C);
  layer_norm(w, "pool.pts_proj1.1", z, N, C);
  relu(z);
  z = linear(w, "pool.pts_proj1.3", z, N, C, C);
  layer_norm(w, "pool.pts_proj1.4", z, N, C);
  Vec g(M * C, -INFINITY);
  for (size_t j = 0; j < N; ++j)
    for (size_t c = 0; c < C; ++c) g[ids[j] * C + c] = std::max(g[ids[j] * C + c], z[j * C + c]);
  Vec cat(N * 2 * C);
  for (size_t j = 0; j < N; ++j)
    for (size_t c = 0; c < C; ++c) {
      cat[j * 2 * C + c] = z[j * C + c];
      cat[j * 2 * C + C + c] = g[ids[j] * C + c];
    }
  Vec h = linear(w, "pool.pts_proj2.0", cat, N, 2 * C, C);
  layer_norm(w, "pool.pts_proj2.1", h, N, C);
  relu(h);
  const Vec logit = linear(w, "pool.pts_proj2.3", h, N, C, 1, false);
  r.weights.resize(N);
  r.sp_feats.assign(M * C, 0.0);
  for (size_t j = 0; j < N; ++j) {
    r.weights[j] = 2.0 * sigmoid(logit[j]);
    for (size_t c = 0; c < C; ++c) r.sp_feats[ids[j] * C + c] += r.weights[j] * feats[j * C + c];
  }
  for (size_t s = 0; s < M; ++s)
    for (size_t c = 0; c < C; ++c) r.sp_feats[s * C + c] = r.sp_feats[s * C + c] / count[s] + g[s * C + c];
  return r;
}

std::vector<uint8_t> block_mask(const Vec& logits, size_t rows, size_t cols) {
  std::vector<uint8_t> b(rows * cols);
  for (size_t r = 0; r < rows; ++r) {
    bool all = true;
    for (size_t c = 0; c < cols; ++c) {
      b[r * cols + c] = sigmoid(logits[r * cols + c]) < 0.5;
      all = all && b[r * cols + c];
    }
    if (all) std::fill(b.begin() + long(r * cols), b.begin() + long((r + 1) * cols), 0);
  }
  return b;
}

Vec pool_block_score(const std::vector<uint8_t>& blocked, size_t Q, size_t N, const Vec& w,
                     const std::vector<int32_t>& ids, size_t M) {
  Vec score(Q * M, 0.0), count(M, 0.0);
  for (size_t j = 0; j < N; ++j) count[size_t(ids[j])] += 1;
  for (size_t q = 0; q < Q; ++q)
    for (size_t j = 0; j < N; ++j) score[q * M + size_t(ids[j])] += blocked[q * N + j] * w[j];
  for (size_t q = 0; q < Q; ++q)
    for (size_t s = 0; s < M; ++s) score[q * M + s] /= count[s];
  return score;
}

std::vector<uint8_t> pool_block_mask(const Vec& score, size_t Q, size_t M) {
  std::vector<uint8_t> b(Q * M);
  for (size_t q = 0; q < Q; ++q) {
    const double lo = *std::min_element(score.begin() + long(q * M), score.begin() + long((q + 1) * M));
    for (size_t s = 0; s < M; ++s) b[q * M + s] = score[q * M + s] > 0.5 && score[q * M + s] != lo;
  }
  return b;
}

Vec attention_core(const Vec& q, const Vec& k, const Vec& v, size_t rows, size_t keys, size_t heads, size_t hd,
                   const std::vector<uint8_t>* mask) {
  const size_t D = heads * hd;
  Vec out(rows * D, 0.0), s(keys);
  for (size_t i = 0; i < rows; ++i)
    for (size_t h = 0; h < heads; ++h) {
      double m = -INFINITY;
      for (size_t j = 0; j < keys; ++j) {
        if (mask && (*mask)[i * keys + j]) {
          s[j] = -INFINITY;
          continue;
        }
        double dot = 0;
        for (size_t c = 0; c < hd; ++c) dot += q[i * D + h * hd + c] * k[j * D + h * hd + c];
        s[j] = dot / std::sqrt(double(hd));
        m = std::max(m, s[j]);
      }
      if (m == -INFINITY) continue;  // fully blocked row: zeros
      double sum = 0;
      for (size_t j = 0; j < keys; ++j) sum += s[j] == -INFINITY ? 0.0 : std::exp(s[j] - m);
      for (size_t j = 0; j < keys; ++j) {
        if (s[j] == -INFINITY) continue;
        const double a = std::exp(s[j] - m) / sum;
        for (size_t c = 0; c < hd; ++c) out[i * D + h * hd + c] += a * v[j * D + h * hd + c];
      }
    }
  return out;
}

DecoderRef query_decoder(const Weights& w, const ModelConfig& cfg, const Vec& sp, const Vec& gap_w,
                         const std::vector<float>& point_feats, const std::vector<float>& xyz,
                         const std::vector<int32_t>& ids, int32_t Mi) {
  const size_t M = size_t(Mi), N = ids.size(), C = size_t(cfg.point_dim()), d = size_t(cfg.d_model);
  const size_t H = size_t(cfg.num_heads), F = size_t(cfg.ffn_dim);
  const std::string D = "decoder.";
  Vec kv = linear(w, D + "input_proj.0", sp, M, C, d);
  layer_norm(w, D + "input_proj.1", kv, M, d);
  relu(kv);
  const Vec mf_sp = mlp2(w, D + "x_mask.0", D + "x_mask.2", sp, M, C, d, d);
  Vec pfeat(N * (C + 3));
  for (size_t j = 0; j < N; ++j) {
    for (size_t a = 0; a < 3; ++a) pfeat[j * (C + 3) + a] = xyz[j * 3 + a];
    for (size_t c = 0; c < C; ++c) pfeat[j * (C + 3) + 3 + c] = point_feats[j * C + c];
  }
  const Vec mf_p = mlp2(w, D + "x_pts_mask.0", D + "x_pts_mask.2", pfeat, N, C + 3, d, d);
  Vec q = mlp2(w, D + "query_proj.0", D + "query_proj.2", sp, M, C, d, d);
  DecoderRef r;
  Vec qn;
  for (int l = 0; l <= cfg.num_decoder_layers; ++l) {
    qn = q;
    layer_norm(w, D + "out_norm", qn, M, d);
    const bool point_level = cfg.mask_pred_mode[size_t(l)] == "P";
    const Vec& mf = point_level ? mf_p : mf_sp;
    const size_t K = point_level ? N : M;
    Vec logits(M * K);
    for (size_t i = 0; i < M; ++i)
      for (size_t j = 0; j < K; ++j) {
        double s = 0;
        for (size_t c = 0; c < d; ++c) s += qn[i * d + c] * mf[j * d + c];
        logits[i * K + j] = s;
      }
    r.mask_logits.push_back(logits);
    if (l == cfg.num_decoder_layers) break;
    std::vector<uint8_t> blocked = block_mask(logits, M, K);
    if (point_level) blocked = pool_block_mask(pool_block_score(blocked, M, N, gap_w, ids, M), M, M);
    const std::string li = std::to_string(l);
    add_norm(w, D + "cross_attn_layers." + li + ".norm", q,
             mha(w, D + "cross_attn_layers." + li + ".attn", q, M, kv, M, d, H, &blocked), M, d);
    const Vec self = mha(w, D + "self_attn_layers." + li + ".attn", q, M, q, M, d, H, nullptr);
    add_norm(w, D + "self_attn_layers." + li + ".norm", q, self, M, d);
    Vec h = linear(w, D + "ffn_layers." + li + ".net.0", q, M, d, F);
    for (auto& x : h) x = 0.5 * x * (1.0 + std::erf(x / std::sqrt(2.0)));
    add_norm(w, D + "ffn_layers." + li + ".norm", q, linear(w, D + "ffn_layers." + li + ".net.3", h, M, F, d), M, d);
  }
  r.queries = qn;
  r.cls = mlp2(w, D + "out_cls.0", D + "out_cls.2", qn, M, d, d, size_t(cfg.num_classes + 1));
  r.boxes = mlp2(w, D + "out_reg.0", D + "out_reg.2", qn, M, d, d, 6);
  r.sem = linear(w, D + "out_sem", qn, M, d, size_t(cfg.num_sem_classes + 1));
  return r;
}

Vec merge_head(const Weights& w, const Vec& queries, size_t K) {
  const auto& cfg = w.config();
  const size_t d = size_t(cfg.d_model), Hd = size_t(cfg.merge_hidden), Dm = size_t(cfg.merge_dim);
  auto norm = [&](const std::string& key, Vec& x, size_t C) {
    if (cfg.merge_norm == model::MergeNorm::layer) return layer_norm(w, key, x, K, C);
    const auto &g = P(w, key + ".weight"), &b = P(w, key + ".bias");
    const auto &mu = P(w, key + ".running_mean"), &var = P(w, key + ".running_var");
    for (size_t r = 0; r < K; ++r)
      for (size_t c = 0; c < C; ++c)
        x[r * C + c] = (x[r * C + c] - mu[c]) / std::sqrt(double(var[c]) + 1e-5) * g[c] + b[c];
  };
  Vec h = linear(w, "merge_head.net.0", queries, K, d, Hd);
  norm("merge_head.net.1", h, Hd);
  relu(h);
  Vec f = linear(w, "merge_head.net.3", h, K, Hd, Dm);
  norm("merge_head.net.4", f, Dm);
  for (size_t r = 0; r < K; ++r) {
    double ss = 0;
    for (size_t c = 0; c < Dm; ++c) ss += f[r * Dm + c] * f[r * Dm + c];
    const double n = std::max(std::sqrt(ss), 1e-12);
    for (size_t c = 0; c < Dm; ++c) f[r * Dm + c] /= n;
  }
  return f;
}

std::vector<std::pair<int32_t, double>> matrix_nms(const Vec& scores, const std::vector<int32_t>& labels,
                                                   const Vec& areas, const Vec& inter) {
  const size_t K = scores.size();
  std::vector<int32_t> ord(K);
  std::iota(ord.begin(), ord.end(), 0);
  std::stable_sort(ord.begin(), ord.end(), [&](int32_t a, int32_t b) { return scores[size_t(a)] > scores[size_t(b)]; });
  // decay_iou[i][j] = triu(iou · same label, diagonal 1) over the sorted candidates.
  Vec iou(K * K, 0.0), comp(K, 0.0);
  for (size_t i = 0; i < K; ++i)
    for (size_t j = 0; j < K; ++j) {
      const size_t a = size_t(ord[i]), b = size_t(ord[j]);
      if (j > i && labels[a] == labels[b]) iou[i * K + j] = inter[a * K + b] / (areas[a] + areas[b] - inter[a * K + b]);
    }
  for (size_t j = 0; j < K; ++j)
    for (size_t i = 0; i < K; ++i) comp[j] = std::max(comp[j], iou[i * K + j]);  // column max
  std::vector<std::pair<int32_t, double>> out;
  for (size_t j = 0; j < K; ++j) {
    double decay = INFINITY;
    for (size_t i = 0; i < K; ++i) decay = std::min(decay, (1.0 - iou[i * K + j]) / (1.0 - comp[i]));
    out.push_back({ord[j], scores[size_t(ord[j])] * decay});
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.second > b.second; });
  return out;
}

std::vector<InstanceRef> postprocess(const Weights& w, const ModelConfig& cfg, const Vec& cls, const Vec& logits,
                                     const Vec& boxes, const Vec& sp_xyz, const Vec& queries, size_t Q, size_t N) {
  const size_t nc = size_t(cfg.num_classes), d = size_t(cfg.d_model);
  // Scores of every (query, class) pair; top-k by descending score, ties by index.
  std::vector<double> pair_score(Q * nc);
  for (size_t q = 0; q < Q; ++q) {
    double m = -INFINITY, s = 0;
    for (size_t c = 0; c <= nc; ++c) m = std::max(m, cls[q * (nc + 1) + c]);
    for (size_t c = 0; c <= nc; ++c) s += std::exp(cls[q * (nc + 1) + c] - m);
    for (size_t c = 0; c < nc; ++c) pair_score[q * nc + c] = std::exp(cls[q * (nc + 1) + c] - m) / s;
  }
  std::vector<int32_t> pairs(Q * nc);
  std::iota(pairs.begin(), pairs.end(), 0);
  std::stable_sort(pairs.begin(), pairs.end(),
                   [&](int32_t a, int32_t b) { return pair_score[size_t(a)] > pair_score[size_t(b)]; });
  pairs.resize(std::min(pairs.size(), size_t(cfg.topk_insts)));
  const size_t K = pairs.size();
  Vec scores(K), areas(K, 0.0), inter(K * K, 0.0), prob(K * N);
  std::vector<int32_t> labels(K);
  for (size_t i = 0; i < K; ++i) {
    const size_t q = size_t(pairs[i]) / nc;
    labels[i] = int32_t(size_t(pairs[i]) % nc);
    double pos_p = 0, pos = 0;
    for (size_t j = 0; j < N; ++j) {
      const double l = logits[q * N + j];
      prob[i * N + j] = sigmoid(l);
      areas[i] += prob[i * N + j];
      if (l > 0) pos_p += prob[i * N + j], pos += 1;
    }
    scores[i] = pair_score[size_t(pairs[i])] * pos_p / (pos + 1e-6);
  }
  for (size_t a = 0; a < K; ++a)
    for (size_t b = 0; b < K; ++b)
      for (size_t j = 0; j < N; ++j) inter[a * K + b] += prob[a * N + j] * prob[b * N + j];
  std::vector<InstanceRef> out;
  for (const auto& [i, score] : matrix_nms(scores, labels, areas, inter)) {
    InstanceRef r;
    r.query = int32_t(size_t(pairs[size_t(i)]) / nc);
    r.label = labels[size_t(i)];
    r.score = score;
    size_t count = 0;
    for (size_t j = 0; j < N; ++j) {
      r.mask.push_back(prob[size_t(i) * N + j] > cfg.sp_score_thr);
      count += r.mask.back();
    }
    if (!(score > cfg.inst_score_thr && count > size_t(cfg.npoint_thr))) continue;
    const size_t q = size_t(r.query);
    for (size_t a = 0; a < 3; ++a) {
      const double centre = sp_xyz[q * 3 + a] + boxes[q * 6 + a], size = std::exp(boxes[q * 6 + 3 + a]);
      r.box.push_back(centre - size / 2);
    }
    for (size_t a = 0; a < 3; ++a) {
      const double centre = sp_xyz[q * 3 + a] + boxes[q * 6 + a], size = std::exp(boxes[q * 6 + 3 + a]);
      r.box.push_back(centre + size / 2);
    }
    if (cfg.merge_head)
      r.merge = merge_head(w, Vec(queries.begin() + long(q * d), queries.begin() + long((q + 1) * d)), 1);
    out.push_back(r);
  }
  return out;
}

}  // namespace esam::ref
