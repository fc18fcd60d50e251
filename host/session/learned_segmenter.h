#pragma once
// The learned ESAM network as the session's frame segmenter (docs/inference.md §3–§6, §7.1).
#include <memory>
#include <string>

#include "esam/model/model.h"
#include "session/segmenter.h"

namespace esam::session {

class LearnedSegmenter : public FrameSegmenter {
 public:
  // Loads and validates the weights (an error names the file and every bad key).
  LearnedSegmenter(gpu::Context& ctx, const std::string& weights_path, model::ModelOptions options = {});
  std::string name() const override;
  model::FrameInstances segment(const model::FrameInput& frame) override;
  void reset() override { model_->reset(); }
  std::vector<std::pair<std::string, double>> last_stage_times() const override;
  const model::Model& model() const { return *model_; }
  // Runs two synthetic frames of num_points points (session/warm_up.h) and forgets them: the pipelines a
  // real frame needs are then built before the stream starts. Returns the milliseconds it took.
  double warm_up(size_t num_points) override;

 private:
  std::unique_ptr<model::Model> model_;
  std::string path_;
};

}  // namespace esam::session
