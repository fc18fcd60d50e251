// ModelConfig <-> the JSON object stored in a weights file's "config" metadata.
#include "esam/model/config.h"

#include <nlohmann/json.hpp>
#include <set>

#include "esam/error.h"

namespace esam::model {

namespace {

template <class T>
void take(const nlohmann::json& j, const char* key, T& out, std::set<std::string>& seen) {
  seen.insert(key);
  if (!j.contains(key)) return;  // absent keys keep the official ESAM-E default
  try {
    out = j.at(key).get<T>();
  } catch (const nlohmann::json::exception&) {
    fail("ModelConfig", std::string("key \"") + key + "\" has the wrong type: " + j.at(key).dump());
  }
}

}  // namespace

ModelConfig ModelConfig::from_json(const std::string& text) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    fail("ModelConfig", std::string("the config is not valid JSON: ") + e.what());
  }
  require(j.is_object(), "ModelConfig", "the config must be a JSON object");
  ModelConfig c;
  std::set<std::string> seen;
  std::string merge_norm = "layer";
  take(j, "variant", c.variant, seen);
  take(j, "in_channels", c.in_channels, seen);
  take(j, "conv0_kernel", c.conv0_kernel, seen);
  take(j, "init_dim", c.init_dim, seen);
  take(j, "planes", c.planes, seen);
  take(j, "layers", c.layers, seen);
  take(j, "memory", c.memory, seen);
  take(j, "d_model", c.d_model, seen);
  take(j, "num_heads", c.num_heads, seen);
  take(j, "ffn_dim", c.ffn_dim, seen);
  take(j, "num_decoder_layers", c.num_decoder_layers, seen);
  take(j, "num_classes", c.num_classes, seen);
  take(j, "num_sem_classes", c.num_sem_classes, seen);
  take(j, "box_head", c.box_head, seen);
  take(j, "merge_head", c.merge_head, seen);
  take(j, "merge_hidden", c.merge_hidden, seen);
  take(j, "merge_dim", c.merge_dim, seen);
  take(j, "merge_norm", merge_norm, seen);
  take(j, "mask_pred_mode", c.mask_pred_mode, seen);
  take(j, "voxel_size", c.voxel_size, seen);
  take(j, "topk_insts", c.topk_insts, seen);
  take(j, "inst_score_thr", c.inst_score_thr, seen);
  take(j, "sp_score_thr", c.sp_score_thr, seen);
  take(j, "npoint_thr", c.npoint_thr, seen);
  take(j, "kmeans_clusters", c.kmeans_clusters, seen);
  take(j, "memory_scale", c.memory_scale, seen);
  std::string pooling = "geometric";
  take(j, "pooling", pooling, seen);
  std::string unknown;
  for (auto& [k, v] : j.items())
    if (!seen.count(k)) unknown += (unknown.empty() ? "" : ", ") + k;
  require(unknown.empty(), "ModelConfig", "unknown config keys: " + unknown);
  require(merge_norm == "layer" || merge_norm == "batch", "ModelConfig",
          "merge_norm must be \"layer\" or \"batch\", not \"" + merge_norm + "\"");
  c.merge_norm = merge_norm == "batch" ? MergeNorm::batch : MergeNorm::layer;
  require(pooling == "geometric" || pooling == "average", "ModelConfig",
          "pooling must be \"geometric\" or \"average\", not \"" + pooling + "\"");
  c.pooling = pooling == "average" ? Pooling::average : Pooling::geometric;
  require(c.in_channels == 3, "ModelConfig", "in_channels must be 3 (normalised rgb)");
  require(c.conv0_kernel % 2 == 1 && c.conv0_kernel >= 1, "ModelConfig", "conv0_kernel must be odd");
  require(c.init_dim > 0 && c.d_model > 0 && c.num_heads > 0 && c.d_model % c.num_heads == 0, "ModelConfig",
          "d_model must be a positive multiple of num_heads");
  for (int i = 0; i < 8; ++i)
    require(c.planes[size_t(i)] > 0 && c.layers[size_t(i)] >= 1, "ModelConfig", "planes and layers must be positive");
  require(c.num_decoder_layers >= 1, "ModelConfig", "num_decoder_layers must be >= 1");
  require(int(c.mask_pred_mode.size()) == c.num_decoder_layers + 1, "ModelConfig",
          "mask_pred_mode needs num_decoder_layers + 1 entries");
  for (auto& m : c.mask_pred_mode) require(m == "SP" || m == "P", "ModelConfig", "mask_pred_mode entries are SP or P");
  require(c.num_classes >= 1 && c.topk_insts >= 1, "ModelConfig", "num_classes and topk_insts must be >= 1");
  require(c.voxel_size > 0, "ModelConfig", "voxel_size must be positive");
  return c;
}

std::string ModelConfig::to_json() const {
  nlohmann::json j = {{"variant", variant},
                      {"in_channels", in_channels},
                      {"conv0_kernel", conv0_kernel},
                      {"init_dim", init_dim},
                      {"planes", planes},
                      {"layers", layers},
                      {"memory", memory},
                      {"d_model", d_model},
                      {"num_heads", num_heads},
                      {"ffn_dim", ffn_dim},
                      {"num_decoder_layers", num_decoder_layers},
                      {"num_classes", num_classes},
                      {"num_sem_classes", num_sem_classes},
                      {"box_head", box_head},
                      {"merge_head", merge_head},
                      {"merge_hidden", merge_hidden},
                      {"merge_dim", merge_dim},
                      {"merge_norm", merge_norm == MergeNorm::batch ? "batch" : "layer"},
                      {"mask_pred_mode", mask_pred_mode},
                      {"voxel_size", voxel_size},
                      {"topk_insts", topk_insts},
                      {"inst_score_thr", inst_score_thr},
                      {"sp_score_thr", sp_score_thr},
                      {"npoint_thr", npoint_thr},
                      {"kmeans_clusters", kmeans_clusters},
                      {"pooling", pooling == Pooling::average ? "average" : "geometric"},
                      {"memory_scale", memory_scale}};
  return j.dump();
}

}  // namespace esam::model
