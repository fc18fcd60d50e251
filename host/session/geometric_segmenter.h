#pragma once
// The training-free baseline's per-frame step: every superpoint with more than min_points points is an
// instance of the frame (mask = its points, box = the axis-aligned box of its points, label 0, score
// n / (n + score_scale) so larger segments rank higher). No merge features: the geometric merging rule
// (merge/similarity_rules.h) matches them across frames by voxel overlap and box IoU.
#include "session/segmenter.h"

namespace esam::session {

struct GeometricSegmenterOptions {
  size_t min_points = 100;    // ESAM's npoint_thr: masks need more than 100 points
  double score_scale = 1000;  // a superpoint of score_scale points scores 0.5
};

class GeometricSegmenter : public FrameSegmenter {
 public:
  explicit GeometricSegmenter(const GeometricSegmenterOptions& options = {}) : options_(options) {}
  std::string name() const override { return "geometric (superpoints as instances)"; }
  model::FrameInstances segment(const model::FrameInput& frame) override;

 private:
  GeometricSegmenterOptions options_;
};

}  // namespace esam::session
