#include "session/sequence_frames.h"

#include <chrono>

#include "esam/error.h"
#include "pipeline/frame_input.h"

namespace esam::session {

namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Forwards to the real mask source, timing it and remembering the image size it was asked about.
class TimedMasks : public pipeline::MaskSource {
 public:
  explicit TimedMasks(pipeline::MaskSource* inner) : inner_(inner) {}
  std::string name() const override { return inner_ ? inner_->name() : "none"; }
  pipeline::MaskSet masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) override {
    require(inner_ != nullptr, "SequenceFeeder", "no 2D mask source for an RGB-D recording");
    width = images.width, height = images.height;
    const auto t0 = Clock::now();
    auto m = inner_->masks_for(seq, index, images);
    ms += ms_since(t0);
    return m;
  }
  pipeline::MaskSource* inner_;
  double ms = 0;
  int width = 0, height = 0;
};

}  // namespace

SequenceFeeder::SequenceFeeder(const io::Sequence& seq, pipeline::MaskSource* masks, bool overlap)
    : seq_(seq), masks_(masks), overlap_(overlap) {}

// A background preparation still running finishes before the sequence it reads goes away.
SequenceFeeder::~SequenceFeeder() {
  if (next_.valid()) next_.wait();
}

std::string SequenceFeeder::mask_source_name() const {
  return seq_.format == "processed" ? "stored superpoints" : (masks_ ? masks_->name() : "none");
}

pipeline::PreparedFrame SequenceFeeder::prepare_now(size_t i, const pipeline::FrameOptions& options,
                                                    const io::RgbdImages* decoded,
                                                    std::vector<StageTime>& stages) const {
  const auto t0 = Clock::now();
  if (seq_.format == "processed") {
    pipeline::PreparedFrame f = pipeline::prepare_processed_frame(seq_, i);
    stages.push_back({"prepare", ms_since(t0)});
    return f;
  }
  TimedMasks masks(masks_);
  pipeline::PreparedFrame f = pipeline::prepare_sequence_frame(seq_, i, masks, options, decoded);
  const double total = ms_since(t0);
  stages.push_back({"2D masks", masks.ms});
  stages.push_back({"prepare", total - masks.ms});
  return f;
}

SequenceFeeder::Ahead SequenceFeeder::prepare_ahead(size_t i, const pipeline::FrameOptions& options) const {
  Ahead a;
  a.index = i;
  const bool device_masks = seq_.format != "processed" && masks_ && masks_->uses_device();
  if (!device_masks) {
    a.frame = prepare_now(i, options, nullptr, a.stages);
  } else if (io::pose_is_finite(seq_.frames[i].pose)) {
    const auto t0 = Clock::now();
    a.images = io::read_images(seq_.frames[i]);
    a.stages.push_back({"read images", ms_since(t0)});
  }
  return a;
}

FrameResult SequenceFeeder::push(OnlineSession& session, size_t i) {
  require(i < seq_.frames.size(), "SequenceFeeder", seq_.dir + " has no frame " + std::to_string(i));
  const pipeline::FrameOptions& options = session.options().frame;
  std::vector<StageTime> stages, ahead;
  if (overlap_ && next_.valid() && next_index_ == i) {
    const auto t0 = Clock::now();
    Ahead a = next_.get();  // rethrows what preparing frame i threw
    stages.push_back({"wait for input", ms_since(t0)});
    ahead = std::move(a.stages);
    if (a.frame) {
      last_ = std::move(*a.frame);
    } else {
      last_ = prepare_now(i, options, a.images ? &*a.images : nullptr, stages);
    }
  } else {
    if (next_.valid()) next_.wait();  // a frame prepared ahead that is not the one asked for is dropped
    next_ = {};
    last_ = prepare_now(i, options, nullptr, stages);
  }
  // Frame i+1's host work runs while frame i is on the device; `options` belong to the session and do
  // not change between pushes.
  if (overlap_ && i + 1 < seq_.frames.size()) {
    next_index_ = i + 1;
    next_ = std::async(std::launch::async, [this, n = i + 1, options] { return prepare_ahead(n, options); });
  }
  if (seq_.format != "processed" && last_.width > 0)
    session.set_camera({seq_.frames[i].pose, seq_.K, last_.width, last_.height});
  FrameResult r = session.push(last_, std::move(stages));
  r.ahead = std::move(ahead);
  return r;
}

}  // namespace esam::session
