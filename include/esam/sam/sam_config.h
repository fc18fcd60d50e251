#pragma once
// The architecture of a SAM-family model as its weights file states it (metadata "architecture"):
// a TinyViT image encoder (MobileSAM) and SAM's prompt encoder + two-way-transformer mask decoder.
#include <cstdint>
#include <string>
#include <vector>

namespace esam::sam {

struct SamDecoderConfig {
  int transformer_dim = 256;
  int depth = 2;
  int num_heads = 8;
  int mlp_dim = 2048;
  int attention_downsample = 2;   // the cross attentions' internal dim is transformer_dim / this
  int num_multimask_outputs = 3;  // mask tokens = this + 1 (token 0 is the single-mask output)
  int iou_head_depth = 3;
  int iou_head_hidden_dim = 256;
};

struct SamConfig {
  int img_size = 1024;
  int in_chans = 3;
  std::vector<int> embed_dims{64, 128, 160, 320};
  std::vector<int> depths{2, 2, 6, 2};
  std::vector<int> num_heads{2, 4, 5, 10};
  std::vector<int> window_sizes{7, 7, 14, 7};
  float mlp_ratio = 4.f;
  float mbconv_expand_ratio = 4.f;
  std::vector<int> downsample_strides{2, 2, 1};  // the patch mergings after stages 0, 1, 2
  int neck_dim = 256;
  float layer_norm_eps = 1e-5f;
  float layer_norm2d_eps = 1e-6f;
  SamDecoderConfig decoder;

  // Side of the feature map entering stage s (0..3) and of the image embedding.
  int stage_side(int s) const;
  int embedding_side() const { return stage_side(3); }
  int low_res_side() const { return 4 * embedding_side(); }
  int mask_tokens() const { return decoder.num_multimask_outputs + 1; }

  // Parses the metadata JSON; throws esam::Error naming the bad field (inconsistent sizes included).
  static SamConfig from_json(const std::string& json);
  std::string to_json() const;
};

}  // namespace esam::sam
