// The tensor names and shapes of a SAM weights file (PyTorch names and layouts, BatchNorm folded into the
// TinyViT convs), and the load-time validation against them.
#include <filesystem>

#include "esam/error.h"
#include "esam/sam/sam_model.h"

namespace esam::sam {

using Shape = std::vector<int64_t>;

std::map<std::string, Shape> expected_sam_tensors(const SamConfig& c) {
  std::map<std::string, Shape> t;
  auto conv = [&](const std::string& name, int64_t out, int64_t in, int64_t k) {
    t[name + ".c.weight"] = {out, in, k, k};
    t[name + ".c.bias"] = {out};
  };
  auto linear = [&](const std::string& name, int64_t out, int64_t in) {
    t[name + ".weight"] = {out, in};
    t[name + ".bias"] = {out};
  };
  auto norm = [&](const std::string& name, int64_t dim) {
    t[name + ".weight"] = {dim};
    t[name + ".bias"] = {dim};
  };
  const std::string ie = "image_encoder.";
  const auto& E = c.embed_dims;
  conv(ie + "patch_embed.seq.0", E[0] / 2, 3, 3);
  conv(ie + "patch_embed.seq.2", E[0], E[0] / 2, 3);
  const int64_t hidden0 = int64_t(E[0] * c.mbconv_expand_ratio);
  for (int i = 0; i < c.depths[0]; ++i) {
    const std::string b = ie + "layers.0.blocks." + std::to_string(i) + ".";
    conv(b + "conv1", hidden0, E[0], 1);
    conv(b + "conv2", hidden0, 1, 3);
    conv(b + "conv3", E[0], hidden0, 1);
  }
  for (int L = 0; L < 3; ++L) {
    const std::string d = ie + "layers." + std::to_string(L) + ".downsample.";
    conv(d + "conv1", E[L + 1], E[L], 1);
    conv(d + "conv2", E[L + 1], 1, 3);
    conv(d + "conv3", E[L + 1], E[L + 1], 1);
  }
  for (int L = 1; L < 4; ++L) {
    const int64_t dim = E[size_t(L)], win = c.window_sizes[size_t(L)], n = win * win;
    const int64_t hidden = int64_t(dim * c.mlp_ratio);
    for (int i = 0; i < c.depths[size_t(L)]; ++i) {
      const std::string b = ie + "layers." + std::to_string(L) + ".blocks." + std::to_string(i) + ".";
      norm(b + "attn.norm", dim);
      linear(b + "attn.qkv", 3 * dim, dim);
      t[b + "attn.attention_bias_table"] = {c.num_heads[size_t(L)], n, n};
      linear(b + "attn.proj", dim, dim);
      conv(b + "local_conv", dim, 1, 3);
      norm(b + "mlp.norm", dim);
      linear(b + "mlp.fc1", hidden, dim);
      linear(b + "mlp.fc2", dim, hidden);
    }
  }
  t[ie + "neck.0.weight"] = {c.neck_dim, E[3], 1, 1};
  norm(ie + "neck.1", c.neck_dim);
  t[ie + "neck.2.weight"] = {c.neck_dim, c.neck_dim, 3, 3};
  norm(ie + "neck.3", c.neck_dim);

  const auto& dc = c.decoder;
  const int64_t D = dc.transformer_dim, inner = D / dc.attention_downsample;
  const std::string pe = "prompt_encoder.";
  t[pe + "pe_layer.positional_encoding_gaussian_matrix"] = {2, D / 2};
  for (int i = 0; i < 4; ++i) t[pe + "point_embeddings." + std::to_string(i) + ".weight"] = {1, D};
  t[pe + "not_a_point_embed.weight"] = {1, D};
  t[pe + "no_mask_embed.weight"] = {1, D};
  const std::string md = "mask_decoder.";
  t[md + "iou_token.weight"] = {1, D};
  t[md + "mask_tokens.weight"] = {c.mask_tokens(), D};
  auto attention = [&](const std::string& name, int64_t internal) {
    linear(name + ".q_proj", internal, D);
    linear(name + ".k_proj", internal, D);
    linear(name + ".v_proj", internal, D);
    linear(name + ".out_proj", D, internal);
  };
  for (int l = 0; l < dc.depth; ++l) {
    const std::string b = md + "transformer.layers." + std::to_string(l) + ".";
    attention(b + "self_attn", D);
    attention(b + "cross_attn_token_to_image", inner);
    attention(b + "cross_attn_image_to_token", inner);
    for (int k = 1; k <= 4; ++k) norm(b + "norm" + std::to_string(k), D);
    linear(b + "mlp.lin1", dc.mlp_dim, D);
    linear(b + "mlp.lin2", D, dc.mlp_dim);
  }
  attention(md + "transformer.final_attn_token_to_image", inner);
  norm(md + "transformer.norm_final_attn", D);
  t[md + "output_upscaling.0.weight"] = {D, D / 4, 2, 2};
  t[md + "output_upscaling.0.bias"] = {D / 4};
  norm(md + "output_upscaling.1", D / 4);
  t[md + "output_upscaling.3.weight"] = {D / 4, D / 8, 2, 2};
  t[md + "output_upscaling.3.bias"] = {D / 8};
  for (int m = 0; m < c.mask_tokens(); ++m) {
    const std::string h = md + "output_hypernetworks_mlps." + std::to_string(m) + ".layers.";
    linear(h + "0", D, D);
    linear(h + "1", D, D);
    linear(h + "2", D / 8, D);
  }
  for (int l = 0; l < dc.iou_head_depth; ++l) {
    const int64_t in = l == 0 ? D : dc.iou_head_hidden_dim;
    const int64_t out = l + 1 == dc.iou_head_depth ? c.mask_tokens() : dc.iou_head_hidden_dim;
    linear(md + "iou_prediction_head.layers." + std::to_string(l), out, in);
  }
  return t;
}

model::Weights SamModel::load_weights(const std::string& path) {
  const char* where = "SAM weights";
  require(std::filesystem::exists(path), where,
          "weights file not found: " + path + " (install them with tools/fetch_sam.sh)");
  model::Weights w = model::Weights::read(path);
  auto fmt = w.metadata().find("format");
  require(fmt != w.metadata().end() && fmt->second == "esam-vk-sam", where,
          path +
              ": metadata \"format\" must be \"esam-vk-sam\" (not a SAM weights file; convert the ONNX "
              "model with tools/convert_sam_onnx.py)");
  auto arch = w.metadata().find("architecture");
  require(arch != w.metadata().end(), where, path + ": metadata has no \"architecture\"");
  SamConfig cfg;
  try {
    cfg = SamConfig::from_json(arch->second);
  } catch (const Error& e) {
    fail(where, path + ": " + e.what());
  }
  const auto expected = expected_sam_tensors(cfg);
  std::string problems;
  int count = 0;
  auto note = [&](const std::string& s) {
    if (++count <= 8) problems += "\n  " + s;
  };
  for (const auto& [key, shape] : expected) {
    if (!w.has(key)) {
      note("missing tensor " + key + " " + gpu::shape_str(gpu::Shape(shape.begin(), shape.end())));
      continue;
    }
    const auto& h = w.tensors().at(key);
    if (h.shape != shape)
      note("tensor " + key + " has shape " + gpu::shape_str(gpu::Shape(h.shape.begin(), h.shape.end())) +
           ", expected " + gpu::shape_str(gpu::Shape(shape.begin(), shape.end())));
  }
  for (const auto& [key, h] : w.tensors())
    if (!expected.count(key)) note("unknown tensor " + key);
  if (count > 8) problems += "\n  ... and " + std::to_string(count - 8) + " more";
  require(count == 0, where, path + " does not match its architecture:" + problems);
  return w;
}

}  // namespace esam::sam
