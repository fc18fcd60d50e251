#pragma once
// The architecture of one member of the ESAM family, read from a weights file's metadata ("config"):
// the official ESAM-E / ESAM sizes, or smaller models of the same structure (tests, the trained small model).
#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace esam::model {

enum class MergeNorm { layer, batch };  // ESAM-E: LayerNorm merge head; ESAM (SAM): BatchNorm1d
// Superpoint pooling: ESAM's geometric-aware pooling (docs/inference.md §4), or the plain mean of the point features
// with unit weights (the paper's "average pooling" ablation; the pooling MLP's weights are then unused).
enum class Pooling { geometric, average };

struct ModelConfig {
  std::string variant = "esam-e";  // esam-e | esam | a preset name of a smaller model
  int32_t in_channels = 3;
  int32_t conv0_kernel = 5;
  int32_t init_dim = 32;                                              // conv0 output (out_p1)
  std::array<int32_t, 8> planes{32, 64, 128, 256, 256, 128, 96, 96};  // block1..block8 channels
  std::array<int32_t, 8> layers{2, 3, 4, 6, 2, 2, 2, 2};              // BasicBlocks per stage
  bool memory = true;                                                 // the four memory adapters (online model)
  int32_t d_model = 256, num_heads = 8, ffn_dim = 1024, num_decoder_layers = 3;
  int32_t num_classes = 1;        // instance classes (1 = class-agnostic); cls head has num_classes + 1 outputs
  int32_t num_sem_classes = 200;  // semantic head has num_sem_classes + 1 outputs
  bool box_head = true;
  bool merge_head = true;
  int32_t merge_hidden = 512, merge_dim = 256;
  MergeNorm merge_norm = MergeNorm::layer;
  std::vector<std::string> mask_pred_mode{"SP", "SP", "P", "P"};  // per head level 0..3
  // Inference constants (docs/inference.md §1).
  float voxel_size = 0.02f;
  int32_t topk_insts = 20;
  float inst_score_thr = 0.3f, sp_score_thr = 0.4f;
  int32_t npoint_thr = 100;
  int32_t kmeans_clusters = 20;
  float memory_scale = 2.5f;
  Pooling pooling = Pooling::geometric;  // "pooling" key; absent = geometric (official checkpoints)

  int32_t point_dim() const { return planes[7]; }  // backbone output = pooling channels (96)
  // Mask levels: whether any head is point-level (the x_pts_mask features are then needed), and whether the
  // last level has the given mode ("SP": its superpoint logits are broadcast to the points).
  bool any_point_level() const {
    return std::find(mask_pred_mode.begin(), mask_pred_mode.end(), "P") != mask_pred_mode.end();
  }
  bool last_level_is(const char* mode) const { return !mask_pred_mode.empty() && mask_pred_mode.back() == mode; }
  // Parses the JSON object stored under the "config" metadata key; unknown keys are an error.
  static ModelConfig from_json(const std::string& json);
  std::string to_json() const;
};

}  // namespace esam::model
