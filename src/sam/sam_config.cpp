// SamConfig: parsing and the consistency checks that the encoder and decoder rely on.
#include "esam/sam/sam_config.h"

#include <nlohmann/json.hpp>

#include "esam/error.h"

namespace esam::sam {

int SamConfig::stage_side(int s) const {
  int side = img_size / 4;  // the patch embedding's two stride-2 convs
  for (int i = 0; i < s && i < int(downsample_strides.size()); ++i)
    side = (side - 1) / downsample_strides[size_t(i)] + 1;
  return side;
}

namespace {

template <class T>
void get(const nlohmann::json& j, const char* key, T& out) {
  if (!j.contains(key)) return;  // absent: the default
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    fail("SAM architecture", std::string("field \"") + key + "\" has the wrong type");
  }
}

}  // namespace

SamConfig SamConfig::from_json(const std::string& text) {
  const char* where = "SAM architecture";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail(where, std::string("metadata \"architecture\" is not JSON (") + e.what() + ")");
  }
  require(j.is_object(), where, "metadata \"architecture\" is not a JSON object");
  static const char* known[] = {"img_size",
                                "in_chans",
                                "embed_dims",
                                "depths",
                                "num_heads",
                                "window_sizes",
                                "mlp_ratio",
                                "mbconv_expand_ratio",
                                "downsample_strides",
                                "neck_dim",
                                "layer_norm_eps",
                                "layer_norm2d_eps",
                                "decoder"};
  for (auto& [k, v] : j.items()) {
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    require(ok, where, "unknown field \"" + k + "\"");
  }
  SamConfig c;
  get(j, "img_size", c.img_size);
  get(j, "in_chans", c.in_chans);
  get(j, "embed_dims", c.embed_dims);
  get(j, "depths", c.depths);
  get(j, "num_heads", c.num_heads);
  get(j, "window_sizes", c.window_sizes);
  get(j, "mlp_ratio", c.mlp_ratio);
  get(j, "mbconv_expand_ratio", c.mbconv_expand_ratio);
  get(j, "downsample_strides", c.downsample_strides);
  get(j, "neck_dim", c.neck_dim);
  get(j, "layer_norm_eps", c.layer_norm_eps);
  get(j, "layer_norm2d_eps", c.layer_norm2d_eps);
  if (j.contains("decoder")) {
    const auto& d = j["decoder"];
    require(d.is_object(), where, "\"decoder\" is not an object");
    get(d, "transformer_dim", c.decoder.transformer_dim);
    get(d, "depth", c.decoder.depth);
    get(d, "num_heads", c.decoder.num_heads);
    get(d, "mlp_dim", c.decoder.mlp_dim);
    get(d, "attention_downsample", c.decoder.attention_downsample);
    get(d, "num_multimask_outputs", c.decoder.num_multimask_outputs);
    get(d, "iou_head_depth", c.decoder.iou_head_depth);
    get(d, "iou_head_hidden_dim", c.decoder.iou_head_hidden_dim);
  }
  // The encoder is four stages (one MBConv stage, three TinyViT stages).
  require(c.embed_dims.size() == 4 && c.depths.size() == 4 && c.num_heads.size() == 4 && c.window_sizes.size() == 4,
          where, "embed_dims, depths, num_heads and window_sizes need 4 entries each");
  require(c.downsample_strides.size() == 3, where, "downsample_strides needs 3 entries");
  require(c.in_chans == 3, where, "in_chans must be 3 (RGB)");
  require(c.img_size >= 32 && c.img_size <= 4096 && c.img_size % 16 == 0, where,
          "img_size must be a multiple of 16 in [32, 4096], got " + std::to_string(c.img_size));
  for (int s : c.downsample_strides) require(s == 1 || s == 2, where, "downsample_strides must be 1 or 2");
  require(c.stage_side(3) * 16 == c.img_size, where,
          "the strides must bring img_size down to img_size / 16 (SAM's image embedding grid)");
  for (size_t i = 0; i < 4; ++i) {
    require(c.embed_dims[i] > 0 && c.embed_dims[i] % 4 == 0, where, "embed_dims must be positive multiples of 4");
    require(c.depths[i] > 0 && c.window_sizes[i] > 0, where, "depths and window_sizes must be positive");
    require(c.num_heads[i] > 0 && c.embed_dims[i] % c.num_heads[i] == 0, where,
            "num_heads[" + std::to_string(i) + "] must divide embed_dims");
    const int kd = c.embed_dims[i] / c.num_heads[i];
    require(i == 0 || (kd % 4 == 0 && kd <= 64), where, "the key dim per head must be a multiple of 4 and <= 64");
  }
  require(c.embed_dims[0] % 8 == 0, where, "embed_dims[0] must be a multiple of 8 (the patch embedding's half)");
  require(c.mlp_ratio > 0 && c.mbconv_expand_ratio > 0, where, "mlp_ratio and mbconv_expand_ratio must be positive");
  const auto& d = c.decoder;
  require(c.neck_dim == d.transformer_dim, where, "neck_dim must equal decoder.transformer_dim");
  require(d.transformer_dim % 32 == 0, where, "decoder.transformer_dim must be a multiple of 32");
  require(d.depth >= 1 && d.num_heads >= 1 && d.mlp_dim >= 1 && d.attention_downsample >= 1, where,
          "decoder depth, num_heads, mlp_dim and attention_downsample must be positive");
  const int internal = d.transformer_dim / d.attention_downsample;
  require(internal % d.num_heads == 0 && d.transformer_dim % d.num_heads == 0, where,
          "decoder.num_heads must divide the attention dims");
  require((internal / d.num_heads) % 4 == 0 && (d.transformer_dim / d.num_heads) <= 64, where,
          "the decoder's head dims must be multiples of 4 and <= 64");
  require(d.num_multimask_outputs == 3, where, "decoder.num_multimask_outputs must be 3");
  require(d.iou_head_depth >= 1 && d.iou_head_hidden_dim >= 1, where, "decoder.iou_head_* must be positive");
  return c;
}

std::string SamConfig::to_json() const {
  nlohmann::json d = {{"transformer_dim", decoder.transformer_dim},
                      {"depth", decoder.depth},
                      {"num_heads", decoder.num_heads},
                      {"mlp_dim", decoder.mlp_dim},
                      {"attention_downsample", decoder.attention_downsample},
                      {"num_multimask_outputs", decoder.num_multimask_outputs},
                      {"iou_head_depth", decoder.iou_head_depth},
                      {"iou_head_hidden_dim", decoder.iou_head_hidden_dim}};
  nlohmann::json j = {{"img_size", img_size},
                      {"in_chans", in_chans},
                      {"embed_dims", embed_dims},
                      {"depths", depths},
                      {"num_heads", num_heads},
                      {"window_sizes", window_sizes},
                      {"mlp_ratio", mlp_ratio},
                      {"mbconv_expand_ratio", mbconv_expand_ratio},
                      {"downsample_strides", downsample_strides},
                      {"neck_dim", neck_dim},
                      {"layer_norm_eps", layer_norm_eps},
                      {"layer_norm2d_eps", layer_norm2d_eps},
                      {"decoder", d}};
  return j.dump();
}

}  // namespace esam::sam
