// MobileSAM's TinyViT image encoder over channels-last feature maps: patch embedding, an MBConv stage,
// three stages of TinyViT blocks (window attention over zero-padded windows with learned bias tables,
// a depthwise local conv, an MLP) with patch mergings between them, and the neck.
#include <cmath>

#include "esam/error.h"
#include "esam/ops/attention.h"
#include "esam/ops/broadcast.h"
#include "esam/ops/conv2d.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gemm.h"
#include "esam/ops/layernorm.h"
#include "esam/ops/window.h"
#include "sam/sam_internal.h"

namespace esam::sam::detail {

using gpu::Tensor;
using ops::Epilogue;

gpu::Tensor reshaped(const Tensor& t, gpu::Shape shape) {
  Tensor r = t;
  r.shape = std::move(shape);
  require(r.numel() == t.numel(), "sam", "reshape of " + t.describe() + " to " + gpu::shape_str(r.shape));
  return r;
}

const Tensor& Stages::weight(const std::string& key) const { return w.device(rec.context(), key); }

Tensor linear(const Stages& s, const Tensor& x, const std::string& name, ops::Epilogue epi) {
  const Tensor& w = s.weight(name + ".weight");
  const int64_t out = w.dim(0);
  Tensor y = s.tensor({x.rows(), out});
  ops::gemm(s.rec, reshaped(x, {x.rows(), x.cols()}), reshaped(w, {out, w.numel() / out}), &s.weight(name + ".bias"), y,
            epi);
  return y;
}

namespace {

Tensor depthwise(const Stages& s, const Tensor& x_hwc, const std::string& conv, uint32_t stride, Epilogue epi) {
  const int64_t H = x_hwc.dim(0), W = x_hwc.dim(1), C = x_hwc.dim(2);
  const int64_t Ho = (H - 1) / stride + 1, Wo = (W - 1) / stride + 1;
  Tensor y = s.tensor({Ho, Wo, C});
  ops::Conv2dArgs a;
  a.stride = stride;
  a.pad = 1;
  a.epilogue = epi;
  ops::depthwise_conv2d_nhwc(s.rec, reshaped(x_hwc, {1, H, W, C}), s.weight(conv + ".weight"),
                             &s.weight(conv + ".bias"), reshaped(y, {1, Ho, Wo, C}), a);
  return y;
}

// MBConv: 1×1 expand + GELU, 3×3 depthwise + GELU, 1×1 project, residual, GELU.
Tensor mbconv(const Stages& s, const Tensor& x, const std::string& b) {
  const int64_t H = x.dim(0), W = x.dim(1), C = x.dim(2);
  const int64_t hidden = int64_t(C * s.cfg.mbconv_expand_ratio);
  Tensor h1 = linear(s, x, b + "conv1.c", Epilogue::gelu);
  Tensor h2 = depthwise(s, reshaped(h1, {H, W, hidden}), b + "conv2.c", 1, Epilogue::gelu);
  Tensor h3 = linear(s, h2, b + "conv3.c", Epilogue::none);
  Tensor y = reshaped(h3, {H, W, C});
  ops::binary(s.rec, ops::Binary::add, y, x, y);
  ops::unary(s.rec, ops::Unary::gelu, y, y);
  return y;
}

// Patch merging: 1×1 + GELU, 3×3 depthwise (stride) + GELU, 1×1.
Tensor patch_merging(const Stages& s, const Tensor& x, const std::string& d, int64_t out, uint32_t stride) {
  const int64_t H = x.dim(0), W = x.dim(1);
  Tensor h1 = linear(s, x, d + "conv1.c", Epilogue::gelu);
  Tensor h2 = depthwise(s, reshaped(h1, {H, W, out}), d + "conv2.c", stride, Epilogue::gelu);
  Tensor h3 = linear(s, h2, d + "conv3.c", Epilogue::none);
  return reshaped(h3, {h2.dim(0), h2.dim(1), out});
}

// TinyViT block over x [H, W, C], in place: x += windowed attention; x = local_conv(x); x += MLP(x).
Tensor tinyvit_block(const Stages& s, const Tensor& x, const std::string& b, int heads, int win) {
  const int64_t H = x.dim(0), W = x.dim(1), C = x.dim(2);
  const int64_t nh = (H + win - 1) / win, nw = (W + win - 1) / win, nwin = nh * nw, N = int64_t(win) * win;
  const uint32_t kd = uint32_t(C / heads);
  Tensor windows = s.tensor({nwin, N, C});
  ops::window_partition(s.rec, reshaped(x, {1, H, W, C}), uint32_t(win), windows);
  ops::layer_norm(s.rec, windows, &s.weight(b + "attn.norm.weight"), &s.weight(b + "attn.norm.bias"), windows,
                  s.cfg.layer_norm_eps);
  Tensor qkv = linear(s, windows, b + "attn.qkv");
  Tensor att = s.tensor({nwin * N, C});
  ops::AttentionArgs a;
  a.batch = uint32_t(nwin);
  a.heads = uint32_t(heads);
  a.queries = a.keys = uint32_t(N);
  a.head_dim = kd;
  a.scale = 1.f / std::sqrt(float(kd));
  a.bias = &s.weight(b + "attn.attention_bias_table");
  const uint32_t row3 = uint32_t(3 * C), bs3 = uint32_t(N) * row3;
  ops::attention(s.rec, {&qkv, 0, bs3, row3, 3 * kd}, {&qkv, kd, bs3, row3, 3 * kd}, {&qkv, 2 * kd, bs3, row3, 3 * kd},
                 {&att, 0, uint32_t(N * C), uint32_t(C), kd}, a);
  Tensor proj = linear(s, att, b + "attn.proj");
  Tensor x1 = reshaped(x, {1, H, W, C});
  ops::window_reverse(s.rec, reshaped(proj, {nwin, N, C}), uint32_t(win), &x1, x1);
  Tensor x2 = depthwise(s, x, b + "local_conv.c", 1, Epilogue::none);
  Tensor ln = s.tensor({H * W, C});
  ops::layer_norm(s.rec, reshaped(x2, {H * W, C}), &s.weight(b + "mlp.norm.weight"), &s.weight(b + "mlp.norm.bias"), ln,
                  s.cfg.layer_norm_eps);
  Tensor h = linear(s, ln, b + "mlp.fc1", Epilogue::gelu);
  Tensor m = linear(s, h, b + "mlp.fc2");
  ops::binary(s.rec, ops::Binary::add, reshaped(m, {H, W, C}), x2, x2);
  return x2;
}

}  // namespace

Tensor tinyvit_encoder(const Stages& s, const Tensor& input) {
  const SamConfig& c = s.cfg;
  const std::string ie = "image_encoder.";
  const int64_t S = c.img_size, E0 = c.embed_dims[0];
  ops::Conv2dArgs a;
  a.stride = 2;
  a.pad = 1;
  a.epilogue = Epilogue::gelu;
  Tensor p0 = s.tensor({1, S / 2, S / 2, E0 / 2});
  ops::conv2d_nhwc(s.rec, reshaped(input, {1, S, S, 3}), s.weight(ie + "patch_embed.seq.0.c.weight"),
                   &s.weight(ie + "patch_embed.seq.0.c.bias"), p0, a);
  a.epilogue = Epilogue::none;
  Tensor x = s.tensor({S / 4, S / 4, E0});
  ops::conv2d_nhwc(s.rec, p0, s.weight(ie + "patch_embed.seq.2.c.weight"), &s.weight(ie + "patch_embed.seq.2.c.bias"),
                   reshaped(x, {1, S / 4, S / 4, E0}), a);
  s.dump("patch_embed", x);
  for (int L = 0; L < 4; ++L) {
    const std::string layer = ie + "layers." + std::to_string(L) + ".";
    for (int i = 0; i < c.depths[size_t(L)]; ++i) {
      const std::string b = layer + "blocks." + std::to_string(i) + ".";
      x = L == 0 ? mbconv(s, x, b) : tinyvit_block(s, x, b, c.num_heads[size_t(L)], c.window_sizes[size_t(L)]);
      s.dump("layers." + std::to_string(L) + ".blocks." + std::to_string(i), x);
    }
    if (L < 3)
      x = patch_merging(s, x, layer + "downsample.", c.embed_dims[size_t(L) + 1],
                        uint32_t(c.downsample_strides[size_t(L)]));
    s.dump("layers." + std::to_string(L), x);
  }
  const int64_t G = x.dim(0), Dn = c.neck_dim;
  const Tensor& n0 = s.weight(ie + "neck.0.weight");
  Tensor y0 = s.tensor({G * G, Dn});
  ops::gemm(s.rec, reshaped(x, {G * G, x.dim(2)}), reshaped(n0, {Dn, n0.numel() / Dn}), nullptr, y0);
  ops::layer_norm(s.rec, y0, &s.weight(ie + "neck.1.weight"), &s.weight(ie + "neck.1.bias"), y0, c.layer_norm2d_eps);
  Tensor y1 = s.tensor({G, G, Dn});
  ops::Conv2dArgs n2;
  n2.stride = 1;
  n2.pad = 1;
  ops::conv2d_nhwc(s.rec, reshaped(y0, {1, G, G, Dn}), s.weight(ie + "neck.2.weight"), nullptr,
                   reshaped(y1, {1, G, G, Dn}), n2);
  ops::layer_norm(s.rec, reshaped(y1, {G * G, Dn}), &s.weight(ie + "neck.3.weight"), &s.weight(ie + "neck.3.bias"),
                  reshaped(y1, {G * G, Dn}), c.layer_norm2d_eps);
  s.dump("neck", y1);
  return y1;
}

}  // namespace esam::sam::detail
