// The query decoder (docs/inference.md §5) as a sequence of GEMMs, LayerNorms and the masked-attention kernel.
#include "esam/model/query_decoder.h"

#include <string>
#include <vector>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gemm.h"
#include "esam/ops/layernorm.h"
#include "esam/ops/row_reduce.h"
#include "esam/sparse/sparse_ops.h"
#include "model/decoder_kernels.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

namespace {

// Everything one forward pass needs at hand.
struct Ctx {
  gpu::Recorder& rec;
  const Weights& weights;
  int64_t d;

  const Tensor& w(const std::string& key, gpu::Shape shape) const {
    return weights.device(rec.context(), "decoder." + key, shape);
  }
  Tensor scratch(int64_t rows, int64_t cols) const { return rec.scratch(DType::f32, {rows, cols}); }

  // y = Lin(x) with weight [out, in] and bias, optional ReLU/GELU epilogue.
  void linear(const Tensor& x, const std::string& key, int64_t in, int64_t out, const Tensor& y,
              ops::Epilogue epi = ops::Epilogue::none) const {
    ops::gemm(rec, x, w(key + ".weight", {out, in}), &w(key + ".bias", {out}), y, epi);
  }
  // Lin(ReLU(Lin(x))) with the hidden width of the second layer's input.
  Tensor mlp2(const Tensor& x, const std::string& first, const std::string& second, int64_t in, int64_t hidden,
              int64_t out, const Tensor* y = nullptr) const {
    Tensor h = scratch(x.shape[0], hidden);
    linear(x, first, in, hidden, h, ops::Epilogue::relu);
    Tensor o = y ? *y : scratch(x.shape[0], out);
    linear(h, second, hidden, out, o);
    return o;
  }
  void layer_norm(const Tensor& x, const std::string& key, const Tensor& y) const {
    ops::layer_norm(rec, x, &w(key + ".weight", {d}), &w(key + ".bias", {d}), y);
  }
  // x ← LN(x + delta).
  void add_norm(const Tensor& x, const Tensor& delta, const std::string& norm_key) const {
    ops::binary(rec, ops::Binary::add, x, delta, x);
    layer_norm(x, norm_key, x);
  }
};

// PyTorch nn.MultiheadAttention with packed in_proj; queries from x, keys/values from kv (x itself for
// self-attention); mask u32 [Q, keys] or null.
Tensor attention(const Ctx& c, const std::string& prefix, const Tensor& x, const Tensor* kv, const Tensor* mask,
                 int64_t heads) {
  const int64_t d = c.d, Q = x.shape[0];
  const Tensor& w_in = c.w(prefix + ".in_proj_weight", {3 * d, d});
  const Tensor& b_in = c.w(prefix + ".in_proj_bias", {3 * d});
  Tensor att = c.scratch(Q, d);
  using kernels::RowsView;
  if (!kv) {
    Tensor qkv = c.scratch(Q, 3 * d);
    ops::gemm(c.rec, x, w_in, &b_in, qkv);
    const uint32_t s = uint32_t(3 * d);
    kernels::masked_attention(c.rec, RowsView{&qkv, 0, s}, RowsView{&qkv, uint32_t(d), s},
                              RowsView{&qkv, uint32_t(2 * d), s}, uint32_t(Q), uint32_t(Q), uint32_t(heads),
                              uint32_t(d / heads), mask, att);
  } else {
    const int64_t K = kv->shape[0];
    Tensor q = c.scratch(Q, d), kvp = c.scratch(K, 2 * d);
    ops::GemmArgs gq;
    gq.M = uint32_t(Q);
    gq.N = gq.K = uint32_t(d);
    ops::gemm_strided(c.rec, x, w_in, &b_in, q, gq);
    ops::GemmArgs gkv = gq;
    gkv.M = uint32_t(K);
    gkv.N = uint32_t(2 * d);
    gkv.b_off = uint32_t(d * d);
    gkv.bias_off = uint32_t(d);
    ops::gemm_strided(c.rec, *kv, w_in, &b_in, kvp, gkv);
    const uint32_t s = uint32_t(2 * d);
    kernels::masked_attention(c.rec, RowsView{&q, 0, uint32_t(d)}, RowsView{&kvp, 0, s}, RowsView{&kvp, uint32_t(d), s},
                              uint32_t(Q), uint32_t(K), uint32_t(heads), uint32_t(d / heads), mask, att);
  }
  Tensor o = c.scratch(Q, d);
  c.linear(att, prefix + ".out_proj", d, d, o);
  return o;
}

// The hidden layer of x_pts_mask with a ones column, [N, d + 4] = [ReLU(Lin1([x, y, z, F_P])), 1, 0, 0, 0]
// (DecoderResult::point_hidden), in `arena`: post-processing needs it. The bias gets 4 extra entries
// [1, 0, 0, 0] for the ones column. With C % 4 == 0 the input is laid out [x, y, z, 0, F_P] against a
// weight with a zero column, for the RGBA GEMM path.
Tensor point_hidden(const Ctx& c, gpu::Arena& arena, const Tensor& xyz, const Tensor& point_feats) {
  const int64_t N = point_feats.shape[0], C = point_feats.shape[1], d = c.d, dh = d + 4;
  const bool vec4 = C % 4 == 0;
  const int64_t in = vec4 ? C + 4 : C + 3;
  auto& ctx = c.rec.context();
  const Tensor& w_in = c.weights.device_derived(ctx, "decoder.x_pts_mask.0.weight#hidden", {d, in}, [&] {
    const auto& w0 = c.weights.host("decoder.x_pts_mask.0.weight", {d, C + 3});
    std::vector<float> w(size_t(d * in), 0.f);
    for (int64_t o = 0; o < d; ++o)
      for (int64_t i = 0; i < C + 3; ++i)
        w[size_t(o * in + (vec4 && i >= 3 ? i + 1 : i))] = w0.data[size_t(o * (C + 3) + i)];
    return w;
  });
  const Tensor& b_aug = c.weights.device_derived(ctx, "decoder.x_pts_mask.0.bias#hidden", {dh}, [&] {
    std::vector<float> b = c.weights.host("decoder.x_pts_mask.0.bias", {d}).data;
    b.insert(b.end(), {1.f, 0.f, 0.f, 0.f});
    return b;
  });
  Tensor p_feat;
  if (vec4) {
    p_feat = c.rec.scratch(DType::f32, {N, in});
    kernels::point_mask_input(c.rec, xyz, point_feats, p_feat);
  } else {
    p_feat = sparse::concat_channels(c.rec, c.rec.scratch_arena(), xyz, point_feats);
  }
  // Columns [0, d) by the GEMM, the 4 trailing ones [1, 0, 0, 0] by a K = 0 GEMM (C = bias): a d + 4 wide
  // GEMM would run a mostly idle extra column block.
  Tensor h = arena.tensor(DType::f32, {N, dh});
  ops::GemmArgs g;
  g.M = uint32_t(N);
  g.N = uint32_t(d);
  g.K = uint32_t(in);
  g.ldc = uint32_t(dh);
  g.epilogue = ops::Epilogue::relu;
  ops::gemm_strided(c.rec, p_feat, w_in, &b_aug, h, g);
  ops::GemmArgs ones = g;
  ones.N = 4;
  ones.K = 0;
  ones.c_off = uint32_t(d);
  ones.bias_off = uint32_t(d);
  ops::gemm_strided(c.rec, p_feat, w_in, &b_aug, h, ones);
  return h;
}

}  // namespace

DecoderResult query_decoder(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const ModelConfig& cfg,
                            const PoolingResult& pool, const Tensor& point_feats, const Tensor& xyz,
                            const DecoderOptions& options) {
  const char* where = "query_decoder";
  const int64_t C = cfg.point_dim(), d = cfg.d_model, F = cfg.ffn_dim, L = cfg.num_decoder_layers;
  require(
      d > 0 && cfg.num_heads > 0 && d % cfg.num_heads == 0, where,
      "d_model " + std::to_string(d) + " must be a positive multiple of num_heads " + std::to_string(cfg.num_heads));
  require(L >= 0 && cfg.mask_pred_mode.size() == size_t(L + 1), where,
          "mask_pred_mode needs num_decoder_layers + 1 = " + std::to_string(L + 1) + " entries");
  for (const auto& m : cfg.mask_pred_mode)
    require(m == "SP" || m == "P", where, "mask_pred_mode entries must be \"SP\" or \"P\", got \"" + m + "\"");
  const Tensor& sp = pool.sp_feats;
  require(sp.dtype == DType::f32 && sp.shape.size() == 2 && sp.shape[1] == C && sp.shape[0] >= 1, where,
          "sp_feats must be f32 [M >= 1, " + std::to_string(C) + "], got " + sp.describe());
  const int64_t M = sp.shape[0];
  require(point_feats.dtype == DType::f32 && point_feats.shape.size() == 2 && point_feats.shape[1] == C, where,
          "point_feats must be f32 [N, " + std::to_string(C) + "], got " + point_feats.describe());
  const int64_t N = point_feats.shape[0];
  require(xyz.dtype == DType::f32 && xyz.shape == gpu::Shape{N, 3}, where,
          "xyz must be f32 [" + std::to_string(N) + ", 3], got " + xyz.describe());
  require(pool.weights.numel() == N && pool.sp_start.numel() == M + 1, where,
          "the pooling result does not belong to these " + std::to_string(N) + " points and " + std::to_string(M) +
              " superpoints");
  const Ctx c{rec, weights, d};

  // docs/inference.md §5.1 projections.
  Tensor kv = c.scratch(M, d);
  c.linear(sp, "input_proj.0", C, d, kv);
  c.layer_norm(kv, "input_proj.1", kv);
  ops::unary(rec, ops::Unary::relu, kv, kv);
  const Tensor mf_sp = c.mlp2(sp, "x_mask.0", "x_mask.2", C, d, d);
  DecoderResult r;
  if (cfg.any_point_level()) r.point_hidden = point_hidden(c, arena, xyz, point_feats);
  Tensor q = c.mlp2(sp, "query_proj.0", "query_proj.2", C, d, d);

  Tensor qn;
  for (int64_t l = 0; l <= L; ++l) {
    // docs/inference.md §5.2 head at level l; the last level's normalised queries are kept as the object queries.
    qn = l == L ? arena.tensor(DType::f32, {M, d}) : c.scratch(M, d);
    c.layer_norm(q, "out_norm", qn);
    const bool point_level = cfg.mask_pred_mode[size_t(l)] == "P";
    if (l == L && point_level && !options.last_level_logits) {
      r.mask_logits.emplace_back();  // post-processing computes the rows it keeps
      break;
    }
    Tensor logits = arena.tensor(DType::f32, {M, point_level ? N : M});
    if (point_level)
      point_mask_logits(rec, weights, cfg, r, qn, logits);
    else
      ops::gemm(rec, qn, mf_sp, nullptr, logits, ops::Epilogue::none,
                /*varying_n=*/true);  // N: the frame's superpoints
    r.mask_logits.push_back(logits);
    if (l == L) break;

    // docs/inference.md §5.3 layer l: attention mask, then CA → SA → FFN.
    Tensor blocked = rec.scratch(DType::u32, {M, M});
    if (point_level) {  // docs/inference.md §5.4: pool the point-level blocked mask to superpoints
      Tensor row_max = rec.scratch(DType::f32, {M}), score = c.scratch(M, M);
      ops::reduce_rows(rec, ops::RowReduce::max, logits, row_max);
      kernels::pool_block_score(rec, logits, row_max, pool.weights, pool.point_order, pool.sp_start, score);
      kernels::pool_block_mask(rec, score, blocked);
    } else {
      kernels::attention_block_mask(rec, logits, blocked);
    }
    const std::string li = std::to_string(l);
    c.add_norm(q, attention(c, "cross_attn_layers." + li + ".attn", q, &kv, &blocked, cfg.num_heads),
               "cross_attn_layers." + li + ".norm");
    c.add_norm(q, attention(c, "self_attn_layers." + li + ".attn", q, nullptr, nullptr, cfg.num_heads),
               "self_attn_layers." + li + ".norm");
    Tensor h = c.scratch(M, F), o = c.scratch(M, d);
    c.linear(q, "ffn_layers." + li + ".net.0", d, F, h, ops::Epilogue::gelu);
    c.linear(h, "ffn_layers." + li + ".net.3", F, d, o);
    c.add_norm(q, o, "ffn_layers." + li + ".norm");
  }
  r.queries = qn;
  if (!cfg.last_level_is("P")) r.point_hidden = {};

  // Heads of the last level (docs/inference.md §5.2).
  const int64_t ncls = cfg.num_classes + 1, nsem = cfg.num_sem_classes + 1;
  r.cls = arena.tensor(DType::f32, {M, ncls});
  c.mlp2(qn, "out_cls.0", "out_cls.2", d, d, ncls, &r.cls);
  if (cfg.box_head) {
    r.boxes = arena.tensor(DType::f32, {M, 6});
    c.mlp2(qn, "out_reg.0", "out_reg.2", d, d, 6, &r.boxes);
  }
  r.sem = arena.tensor(DType::f32, {M, nsem});
  c.linear(qn, "out_sem", d, nsem, r.sem);
  return r;
}

void point_mask_logits(gpu::Recorder& rec, const Weights& weights, const ModelConfig& cfg, const DecoderResult& dec,
                       const Tensor& queries, const Tensor& logits) {
  const char* where = "point_mask_logits";
  const int64_t d = cfg.d_model, dh = d + 4, Q = queries.shape.at(0);
  require(dec.point_hidden.shape.size() == 2 && dec.point_hidden.shape[1] == dh, where,
          "point_hidden must be [N, " + std::to_string(dh) + "], got " + dec.point_hidden.describe());
  // B = [W2ᵀ; b2; 0; 0; 0] ([d + 4, d]), so q · Bᵀ = [q · W2, q · b2, 0, 0, 0].
  const Tensor& B = weights.device_derived(rec.context(), "decoder.x_pts_mask.2.weight#folded", {dh, d}, [&] {
    const auto& w2 = weights.host("decoder.x_pts_mask.2.weight", {d, d});
    const auto& b2 = weights.host("decoder.x_pts_mask.2.bias", {d});
    std::vector<float> fold(size_t(dh * d), 0.f);
    for (int64_t i = 0; i < d; ++i)
      for (int64_t j = 0; j < d; ++j) fold[size_t(i * d + j)] = w2.data[size_t(j * d + i)];
    for (int64_t j = 0; j < d; ++j) fold[size_t(d * d + j)] = b2.data[size_t(j)];
    return fold;
  });
  Tensor qf = rec.scratch(DType::f32, {Q, dh});
  ops::gemm(rec, queries, B, nullptr, qf);
  ops::gemm(rec, qf, dec.point_hidden, nullptr, logits);
}

}  // namespace esam::model
