#include "session/learned_segmenter.h"

#include <chrono>

#include "session/warm_up.h"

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

double LearnedSegmenter::warm_up(size_t num_points) {
  const auto t0 = std::chrono::steady_clock::now();
  model_->forward(synthetic_room_frame(num_points, 1, 0.f));
  model_->forward(synthetic_room_frame(num_points, 2, 0.1f));  // the adapters with memory
  model_->reset();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

model::FrameInstances LearnedSegmenter::segment(const model::FrameInput& frame) { return model_->forward(frame); }

}  // namespace esam::session
