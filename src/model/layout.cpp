// Expected keys and shapes of an ESAM-family checkpoint (docs/inference.md §10), derived from the configuration.
#include "model/layout.h"

#include "esam/error.h"
#include "esam/model/weights.h"

namespace esam::model {

namespace {

struct Builder {
  TensorLayout out;
  void add(const std::string& key, std::vector<int64_t> shape) { out[key] = std::move(shape); }
  // MinkowskiBatchNorm wraps nn.BatchNorm1d as ".bn".
  void mink_bn(const std::string& p, int64_t c) { plain_bn(p + ".bn", c); }
  void plain_bn(const std::string& p, int64_t c) {
    for (auto* s : {".weight", ".bias", ".running_mean", ".running_var"}) add(p + s, {c});
    add(p + ".num_batches_tracked", {});
  }
  void ln(const std::string& p, int64_t c) {
    add(p + ".weight", {c});
    add(p + ".bias", {c});
  }
  void linear(const std::string& p, int64_t in, int64_t out_c, bool bias = true) {
    add(p + ".weight", {out_c, in});
    if (bias) add(p + ".bias", {out_c});
  }
  void kernel(const std::string& p, int64_t k, int64_t cin, int64_t cout) {
    if (k == 1)
      add(p + ".kernel", {cin, cout});
    else
      add(p + ".kernel", {k * k * k, cin, cout});
  }
  void stage(const std::string& p, int blocks, int64_t cin, int64_t c) {
    for (int b = 0; b < blocks; ++b) {
      std::string q = p + "." + std::to_string(b);
      int64_t in = b == 0 ? cin : c;
      kernel(q + ".conv1", 3, in, c);
      mink_bn(q + ".norm1", c);
      kernel(q + ".conv2", 3, c, c);
      mink_bn(q + ".norm2", c);
      if (in != c) {
        kernel(q + ".downsample.0", 1, in, c);
        mink_bn(q + ".downsample.1", c);
      }
    }
  }
  void attention(const std::string& p, int64_t d) {
    add(p + ".attn.in_proj_weight", {3 * d, d});
    add(p + ".attn.in_proj_bias", {3 * d});
    linear(p + ".attn.out_proj", d, d);
    ln(p + ".norm", d);
  }
};

}  // namespace

TensorLayout expected_layout(const ModelConfig& c) {
  Builder b;
  const auto& P = c.planes;
  const auto& L = c.layers;
  const std::string bb = "backbone.";
  b.kernel(bb + "conv0p1s1", c.conv0_kernel, c.in_channels, c.init_dim);
  b.mink_bn(bb + "bn0", c.init_dim);
  b.kernel(bb + "conv1p1s2", 2, c.init_dim, c.init_dim);
  b.mink_bn(bb + "bn1", c.init_dim);
  b.stage(bb + "block1", L[0], c.init_dim, P[0]);
  int64_t enc_in[4] = {c.init_dim, P[0], P[1], P[2]};
  for (int s = 1; s < 4; ++s) {  // conv2p2s2 … conv4p8s2 and block2 … block4
    std::string conv = "conv" + std::to_string(s + 1) + "p" + std::to_string(1 << s) + "s2";
    b.kernel(bb + conv, 2, P[s - 1], P[s - 1]);
    b.mink_bn(bb + "bn" + std::to_string(s + 1), P[s - 1]);
    b.stage(bb + "block" + std::to_string(s + 1), L[s], enc_in[s], P[s]);
  }
  // Decoder half: convtr{4..7} (stride 16→8 … 2→1), concat with the skip, block{5..8}.
  int64_t skip[4] = {P[2], P[1], P[0], c.init_dim};
  int64_t prev = P[3];
  for (int s = 0; s < 4; ++s) {
    std::string tr = "convtr" + std::to_string(s + 4) + "p" + std::to_string(16 >> s) + "s2";
    b.kernel(bb + tr, 2, prev, P[4 + s]);
    b.mink_bn(bb + "bntr" + std::to_string(s + 4), P[4 + s]);
    b.stage(bb + "block" + std::to_string(s + 5), L[4 + s], P[4 + s] + skip[s], P[4 + s]);
    prev = P[4 + s];
  }
  if (c.memory) {
    for (int i = 0; i < 4; ++i) {
      int64_t C = P[i];
      std::string n = std::to_string(i);
      b.kernel("memory.conv_d1." + n + ".0", 3, C, C);
      b.mink_bn("memory.conv_d1." + n + ".1", C);
      b.kernel("memory.conv_d3." + n + ".0", 3, C, C);
      b.mink_bn("memory.conv_d3." + n + ".1", C);
      b.kernel("memory.conv_convert." + n + ".0", 1, 3 * C, C);
      b.mink_bn("memory.conv_convert." + n + ".1", C);
    }
  }
  const int64_t F = c.point_dim(), D = c.d_model;
  b.linear("pool.pts_proj1.0", 3, F);
  b.ln("pool.pts_proj1.1", F);
  b.linear("pool.pts_proj1.3", F, F);
  b.ln("pool.pts_proj1.4", F);
  b.linear("pool.pts_proj2.0", 2 * F, F);
  b.ln("pool.pts_proj2.1", F);
  b.linear("pool.pts_proj2.3", F, 1, false);
  const std::string d = "decoder.";
  b.linear(d + "input_proj.0", F, D);
  b.ln(d + "input_proj.1", D);
  b.linear(d + "query_proj.0", F, D);
  b.linear(d + "query_proj.2", D, D);
  for (int l = 0; l < c.num_decoder_layers; ++l) {
    std::string n = std::to_string(l);
    b.attention(d + "cross_attn_layers." + n, D);
    b.attention(d + "self_attn_layers." + n, D);
    b.linear(d + "ffn_layers." + n + ".net.0", D, c.ffn_dim);
    b.linear(d + "ffn_layers." + n + ".net.3", c.ffn_dim, D);
    b.ln(d + "ffn_layers." + n + ".norm", D);
  }
  b.ln(d + "out_norm", D);
  b.linear(d + "out_cls.0", D, D);
  b.linear(d + "out_cls.2", D, c.num_classes + 1);
  b.linear(d + "x_mask.0", F, D);
  b.linear(d + "x_mask.2", D, D);
  b.linear(d + "x_pts_mask.0", F + 3, D);
  b.linear(d + "x_pts_mask.2", D, D);
  if (c.box_head) {
    b.linear(d + "out_reg.0", D, D);
    b.linear(d + "out_reg.2", D, 6);
  }
  b.linear(d + "out_sem", D, c.num_sem_classes + 1);
  if (c.merge_head) {
    b.linear("merge_head.net.0", D, c.merge_hidden);
    b.linear("merge_head.net.3", c.merge_hidden, c.merge_dim);
    if (c.merge_norm == MergeNorm::batch) {
      b.plain_bn("merge_head.net.1", c.merge_hidden);
      b.plain_bn("merge_head.net.4", c.merge_dim);
    } else {
      b.ln("merge_head.net.1", c.merge_hidden);
      b.ln("merge_head.net.4", c.merge_dim);
    }
  }
  return b.out;
}

void validate_layout(const Weights& w) {
  TensorLayout want = expected_layout(w.config());
  std::vector<std::string> missing, unexpected, misshaped;
  auto shape_of = [](const std::vector<int64_t>& s) {
    std::string t = "[";
    for (size_t i = 0; i < s.size(); ++i) t += (i ? ", " : "") + std::to_string(s[i]);
    return t + "]";
  };
  for (auto& [k, shape] : want) {
    if (!w.has(k))
      missing.push_back(k);
    else if (w.tensors().at(k).shape != shape)
      misshaped.push_back(k + " is " + shape_of(w.tensors().at(k).shape) + ", expected " + shape_of(shape));
  }
  for (auto& [k, t] : w.tensors())
    if (!want.count(k)) unexpected.push_back(k);
  if (missing.empty() && unexpected.empty() && misshaped.empty()) return;
  auto list = [](const char* what, const std::vector<std::string>& v) {
    if (v.empty()) return std::string();
    std::string s = "\n  " + std::to_string(v.size()) + " " + what + ":";
    for (size_t i = 0; i < v.size() && i < 12; ++i) s += "\n    " + v[i];
    if (v.size() > 12) s += "\n    … and " + std::to_string(v.size() - 12) + " more";
    return s;
  };
  fail("model weights", w.source() + " does not match the " + w.config().variant + " layout (" +
                            std::to_string(want.size()) + " tensors expected)" + list("missing keys", missing) +
                            list("unexpected keys", unexpected) + list("mis-shaped keys", misshaped));
}

}  // namespace esam::model
