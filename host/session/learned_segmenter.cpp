#include "session/learned_segmenter.h"

namespace esam::session {

LearnedSegmenter::LearnedSegmenter(gpu::Context& ctx, const std::string& weights_path, model::ModelOptions options)
    : model_(std::make_unique<model::Model>(ctx, model::Weights::load(weights_path), std::move(options))),
      path_(weights_path) {}

std::string LearnedSegmenter::name() const { return "learned (" + model_->config().variant + ", " + path_ + ")"; }

std::vector<std::pair<std::string, double>> LearnedSegmenter::last_stage_times() const {
  const model::StageTimes& t = model_->last_times();
  const double ms[] = {t.upload, t.voxelize, t.backbone, t.adapters, t.pooling, t.decoder, t.postprocess};
  std::vector<std::pair<std::string, double>> out;
  for (size_t i = 0; i < model::kStageNames.size(); ++i) out.emplace_back(model::kStageNames[i], ms[i]);
  return out;
}

model::FrameInstances LearnedSegmenter::segment(const model::FrameInput& frame) { return model_->forward(frame); }

}  // namespace esam::session
