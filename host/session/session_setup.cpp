#include "session/session_setup.h"

#include "esam/error.h"
#include "session/geometric_segmenter.h"
#include "session/learned_segmenter.h"

namespace esam::session {

merge::MergeRule choose_merge_rule(const std::string& merge, bool has_weights, const char* option) {
  require(merge.empty() || merge == "geometric" || merge == "learned", option,
          "unknown rule '" + merge + "' (learned, geometric)");
  if (merge == "learned") require(has_weights, option, "learned needs the network's weights (or use geometric)");
  // With weights the network segments every frame; its instances are merged by the learned rule unless
  // "geometric" asks for the hand-crafted one (an ablation).
  return has_weights && merge != "geometric" ? merge::MergeRule::learned : merge::MergeRule::geometric;
}

std::unique_ptr<FrameSegmenter> make_segmenter(gpu::Context* ctx, const std::string& weights, SessionOptions& options,
                                               const std::string& dump_dir) {
  if (weights.empty()) return std::make_unique<GeometricSegmenter>();
  require(ctx != nullptr, "make_segmenter", "the learned network needs a device");
  model::ModelOptions mo;
  mo.dump_dir = dump_dir;
  auto learned = std::make_unique<LearnedSegmenter>(*ctx, weights, mo);
  // Superpoints as the model's training data made them (20 k-means clusters with the small-count rule for
  // ESAM-E, 8 without it for ESAM).
  const model::ModelConfig& cfg = learned->model().config();
  options.frame.superpoints.kmeans_clusters = cfg.kmeans_clusters;
  options.frame.superpoints.small_count_rule = cfg.variant != "esam";
  return learned;
}

}  // namespace esam::session
