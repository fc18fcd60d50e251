#include "session/sequence_frames.h"

#include <chrono>

#include "esam/error.h"
#include "pipeline/frame_input.h"

namespace esam::session {

// Forwards to the real mask source, timing it and remembering the image size it was asked about.
class SequenceFeeder::TimedMasks : public pipeline::MaskSource {
 public:
  explicit TimedMasks(pipeline::MaskSource* inner) : inner_(inner) {}
  std::string name() const override { return inner_ ? inner_->name() : "none"; }
  pipeline::MaskSet masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) override {
    require(inner_ != nullptr, "SequenceFeeder", "no 2D mask source for an RGB-D recording");
    width = images.width, height = images.height;
    const auto t0 = std::chrono::steady_clock::now();
    auto m = inner_->masks_for(seq, index, images);
    ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return m;
  }
  pipeline::MaskSource* inner_;
  double ms = 0;
  int width = 0, height = 0;
};

SequenceFeeder::SequenceFeeder(const io::Sequence& seq, pipeline::MaskSource* masks)
    : seq_(seq), masks_(std::make_unique<TimedMasks>(masks)) {}

SequenceFeeder::~SequenceFeeder() = default;

std::string SequenceFeeder::mask_source_name() const {
  return seq_.format == "processed" ? "stored superpoints" : masks_->name();
}

FrameResult SequenceFeeder::push(OnlineSession& session, size_t i) {
  const auto t0 = std::chrono::steady_clock::now();
  masks_->ms = 0;
  masks_->width = masks_->height = 0;
  if (seq_.format == "processed") {
    last_ = pipeline::prepare_processed_frame(seq_, i);
  } else {
    last_ = pipeline::prepare_sequence_frame(seq_, i, *masks_, session.options().frame);
    if (masks_->width > 0) session.set_camera({seq_.frames[i].pose, seq_.K, masks_->width, masks_->height});
  }
  const double total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::vector<StageTime> stages;
  if (seq_.format != "processed") stages.push_back({"2D masks", masks_->ms});
  stages.push_back({"prepare", total - masks_->ms});
  return session.push(last_, std::move(stages));
}

}  // namespace esam::session
