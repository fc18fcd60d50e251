// SAM's mask decoder for a batch of prompts: the two-way transformer (token self-attention, token→image
// and image→token cross-attention), the final token→image attention, the output upscaling, the
// hypernetwork MLPs and the IoU head. The image side that does not depend on the prompt (layer 0's keys,
// their projections and the image→token queries) is computed once per image (decoder_image_side) and
// shared by every prompt of a batch through a zero batch stride.
#include <cmath>

#include "esam/error.h"
#include "esam/ops/attention.h"
#include "esam/ops/broadcast.h"
#include "esam/ops/conv2d.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gemm.h"
#include "esam/ops/layernorm.h"
#include "sam/sam_internal.h"

namespace esam::sam::detail {

using gpu::Tensor;
using ops::Epilogue;

namespace {

Tensor add(const Stages& s, const Tensor& a, const Tensor& b) {
  Tensor y = s.tensor(a.shape);
  if (a.numel() == b.numel())
    ops::binary(s.rec, ops::Binary::add, a, reshaped(b, a.shape), y);
  else
    ops::add_broadcast(s.rec, a, b, y);
  return y;
}

void norm(const Stages& s, const Tensor& x, const std::string& name) {
  ops::layer_norm(s.rec, x, &s.weight(name + ".weight"), &s.weight(name + ".bias"), x, s.cfg.layer_norm_eps);
}

// SAM's Attention: project q, k, v to `internal` dims, multi-head attention, project back. Each side is
// either one set of rows shared by the batch (shared = true) or one set per prompt.
// A side whose projection was computed beforehand (the image's, once per image) passes it as `projected`.
struct Side {
  const Tensor* x;
  uint32_t rows;  // per prompt
  bool shared;
  const Tensor* projected = nullptr;
};
Tensor attend(const Stages& s, const std::string& name, Side q, Side k, Side v, uint32_t batch) {
  const int heads = s.cfg.decoder.num_heads;
  Tensor Q = q.projected ? *q.projected : linear(s, *q.x, name + ".q_proj");
  Tensor K = k.projected ? *k.projected : linear(s, *k.x, name + ".k_proj");
  Tensor V = v.projected ? *v.projected : linear(s, *v.x, name + ".v_proj");
  const uint32_t internal = uint32_t(Q.cols()), hd = internal / uint32_t(heads);
  Tensor out = s.tensor({int64_t(batch) * q.rows, internal});
  ops::AttentionArgs a;
  a.batch = batch;
  a.heads = uint32_t(heads);
  a.queries = q.rows;
  a.keys = k.rows;
  a.head_dim = hd;
  a.scale = 1.f / std::sqrt(float(hd));
  auto operand = [&](const Tensor& t, const Side& side) {
    return ops::AttentionOperand{&t, 0, side.shared ? 0u : side.rows * internal, internal, hd};
  };
  ops::attention(s.rec, operand(Q, q), operand(K, k), operand(V, v), {&out, 0, q.rows * internal, internal, hd}, a);
  return linear(s, out, name + ".out_proj");
}

// A 3-layer MLP over the rows of `x` picked by (offset, stride) in rows, ReLU between layers; the last
// layer writes columns [c_off, c_off + out) of rows of `y` with row stride ldc.
void mlp_rows(const Stages& s, const std::string& name, int layers, const Tensor& x, uint32_t rows, uint32_t row_off,
              uint32_t row_stride, const Tensor& y, uint32_t ldc, uint32_t c_off) {
  const uint32_t D = uint32_t(x.cols());
  Tensor h = x;
  uint32_t off = row_off * D, lda = row_stride * D;
  for (int l = 0; l < layers; ++l) {
    const std::string ln = name + ".layers." + std::to_string(l);
    const Tensor& w = s.weight(ln + ".weight");
    const bool last = l + 1 == layers;
    ops::GemmArgs g;
    g.M = rows;
    g.N = uint32_t(w.dim(0));
    g.K = uint32_t(w.dim(1));
    g.lda = lda;
    g.a_off = off;
    g.epilogue = last ? Epilogue::none : Epilogue::relu;
    Tensor next = last ? y : s.tensor({rows, w.dim(0)});
    if (last) {
      g.ldc = ldc;
      g.c_off = c_off;
    }
    ops::gemm_strided(s.rec, h, w, &s.weight(ln + ".bias"), next, g);
    h = next;
    off = 0;
    lda = g.N;
  }
}

}  // namespace

DecoderImageSide decoder_image_side(const Stages& s, const Tensor& embedding, const Tensor& image_pe) {
  const std::string b = "mask_decoder.transformer.layers.0.";
  DecoderImageSide im;
  // src = embedding + the dense "no mask" embedding; its positional encoding is image_pe.
  im.keys = add(s, embedding, s.weight("prompt_encoder.no_mask_embed.weight"));
  im.keys_pe = add(s, im.keys, image_pe);
  im.t2i_k = linear(s, im.keys_pe, b + "cross_attn_token_to_image.k_proj");
  im.t2i_v = linear(s, im.keys, b + "cross_attn_token_to_image.v_proj");
  im.i2t_q = linear(s, im.keys_pe, b + "cross_attn_image_to_token.q_proj");
  return im;
}

DecoderBatch mask_decoder(const Stages& s, const DecoderImageSide& image, const Tensor& image_pe, const Tensor& tokens,
                          uint32_t P, uint32_t T) {
  const SamConfig& c = s.cfg;
  const std::string tr = "mask_decoder.transformer.";
  const int64_t D = c.decoder.transformer_dim, G = c.embedding_side(), GG = G * G;
  Tensor keys = image.keys;
  bool keys_shared = true;  // layer 0's keys are the image's, the same for every prompt
  Tensor queries = tokens;
  for (int l = 0; l < c.decoder.depth; ++l) {
    const std::string b = tr + "layers." + std::to_string(l) + ".";
    if (l == 0) {
      queries = attend(s, b + "self_attn", {&tokens, T, false}, {&tokens, T, false}, {&tokens, T, false}, P);
    } else {
      Tensor qpe = add(s, queries, tokens);
      Tensor o = attend(s, b + "self_attn", {&qpe, T, false}, {&qpe, T, false}, {&queries, T, false}, P);
      ops::binary(s.rec, ops::Binary::add, queries, o, queries);
    }
    norm(s, queries, b + "norm1");
    Tensor qpe = add(s, queries, tokens);
    const bool first = keys_shared;
    Tensor kpe = first ? image.keys_pe : add(s, keys, image_pe);
    const uint32_t kr = uint32_t(GG);
    Tensor o = attend(s, b + "cross_attn_token_to_image", {&qpe, T, false},
                      {&kpe, kr, keys_shared, first ? &image.t2i_k : nullptr},
                      {&keys, kr, keys_shared, first ? &image.t2i_v : nullptr}, P);
    ops::binary(s.rec, ops::Binary::add, queries, o, queries);
    norm(s, queries, b + "norm2");
    Tensor h = linear(s, queries, b + "mlp.lin1", Epilogue::relu);
    Tensor m = linear(s, h, b + "mlp.lin2");
    ops::binary(s.rec, ops::Binary::add, queries, m, queries);
    norm(s, queries, b + "norm3");
    qpe = add(s, queries, tokens);
    Tensor oi = attend(s, b + "cross_attn_image_to_token", {&kpe, kr, keys_shared, first ? &image.i2t_q : nullptr},
                       {&qpe, T, false}, {&queries, T, false}, P);
    if (keys_shared) {
      ops::add_broadcast(s.rec, oi, keys, oi);  // every prompt's keys now differ
      keys = oi;
      keys_shared = false;
    } else {
      ops::binary(s.rec, ops::Binary::add, keys, oi, keys);
    }
    norm(s, keys, b + "norm4");
    s.dump("dec_layer" + std::to_string(l) + "_queries", queries);
    s.dump("dec_layer" + std::to_string(l) + "_keys", keys);
  }
  {
    Tensor qpe = add(s, queries, tokens);
    Tensor kpe = add(s, keys, image_pe);
    const uint32_t kr = uint32_t(GG);
    Tensor o = attend(s, tr + "final_attn_token_to_image", {&qpe, T, false}, {&kpe, kr, keys_shared},
                      {&keys, kr, keys_shared}, P);
    ops::binary(s.rec, ops::Binary::add, queries, o, queries);
    norm(s, queries, tr + "norm_final_attn");
    s.dump("dec_final_queries", queries);
  }
  // Upscaling: keys [P, G, G, D] → [P, 2G, 2G, D/4] → LayerNorm2d, GELU → [P, 4G, 4G, D/8], GELU.
  const std::string md = "mask_decoder.";
  require(!keys_shared, "SAM decoder", "the transformer needs at least one layer");
  Tensor up1 = s.tensor({P, 2 * G, 2 * G, D / 4});
  ops::conv_transpose2x2_nhwc(s.rec, reshaped(keys, {P, G, G, D}), s.weight(md + "output_upscaling.0.weight"),
                              &s.weight(md + "output_upscaling.0.bias"), up1);
  Tensor up1r = reshaped(up1, {int64_t(P) * 4 * GG, D / 4});
  ops::layer_norm(s.rec, up1r, &s.weight(md + "output_upscaling.1.weight"), &s.weight(md + "output_upscaling.1.bias"),
                  up1r, c.layer_norm2d_eps);
  ops::unary(s.rec, ops::Unary::gelu, up1r, up1r);
  const int64_t L = 4 * G, C8 = D / 8;
  Tensor up2 = s.tensor({P, L, L, C8});
  ops::conv_transpose2x2_nhwc(s.rec, up1, s.weight(md + "output_upscaling.3.weight"),
                              &s.weight(md + "output_upscaling.3.bias"), up2, Epilogue::gelu);
  s.dump("dec_upscaled", up2);
  // Hypernetwork MLPs: mask token m of every prompt → hyper [P, M, D/8].
  const uint32_t M = uint32_t(c.mask_tokens());
  Tensor hyper = s.tensor({P, M, C8});
  for (uint32_t m = 0; m < M; ++m)
    mlp_rows(s, md + "output_hypernetworks_mlps." + std::to_string(m), 3, queries, P, 1 + m, T, hyper, M * uint32_t(C8),
             m * uint32_t(C8));
  DecoderBatch out;
  out.low_res = s.tensor({P, L, L, M});
  ops::GemmArgs g;
  g.M = uint32_t(L * L);
  g.N = M;
  g.K = uint32_t(C8);
  g.batch = P;
  g.sa = uint32_t(L * L * C8);
  g.sb = M * uint32_t(C8);
  g.sc = uint32_t(L * L) * M;
  ops::gemm_strided(s.rec, up2, hyper, nullptr, out.low_res, g);
  out.iou = s.tensor({P, M});
  mlp_rows(s, md + "iou_prediction_head", c.decoder.iou_head_depth, queries, P, 0, T, out.iou, M, 0);
  return out;
}

}  // namespace esam::sam::detail
