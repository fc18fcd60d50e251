// The public Recording: a sequence on disk (io/sequence.h) with its optional mask folder.
#include <cstring>

#include "api/api_internal.h"
#include "esam/error.h"

namespace esam {

Frame RecordedFrame::view() const {
  Frame f;
  f.color = color.empty() ? nullptr : color.data();
  f.color_width = width;
  f.color_height = height;
  f.depth = depth.data();
  f.width = width;
  f.height = height;
  f.depth_scale = depth_scale;
  f.K = K;
  f.pose = pose;
  static const uint8_t no_masks = 0;  // non-null with num_masks 0: "this frame has no masks", not "make some"
  f.masks = has_masks ? (masks.empty() ? &no_masks : masks.data()) : nullptr;
  f.num_masks = num_masks;
  f.name = name;
  return f;
}

Recording::Recording(const std::string& path, const RecordingOptions& options) : impl_(std::make_unique<Impl>()) {
  io::SequenceOptions so;
  so.format = options.format;
  so.scene = options.scene;
  so.every = options.every;
  so.max_frames = options.max_frames;
  so.depth_scale = options.depth_scale;
  if (options.max_depth) so.max_depth = *options.max_depth;
  if (options.intrinsics) so.intrinsics = to_io(*options.intrinsics);
  require(options.every >= 1, "RecordingOptions::every", "must be at least 1");
  impl_->seq = io::open_sequence(path, so);
  if (!options.masks.empty()) {
    require(impl_->seq.format != "processed", options.masks.c_str(),
            "a mask folder for a processed recording (its frames carry their superpoints)");
    require(options.masks != "auto" && options.masks != "segmenter", "RecordingOptions::masks",
            "must be a mask folder (the session's mask source makes masks for frames without them)");
    impl_->masks = pipeline::open_mask_source(options.masks, impl_->seq);
  }
}

Recording::~Recording() = default;
Recording::Recording(Recording&&) noexcept = default;
Recording& Recording::operator=(Recording&&) noexcept = default;

std::vector<std::string> Recording::scenes(const std::string& root) { return io::list_scenes(root); }

size_t Recording::size() const { return impl_->seq.frames.size(); }
std::string Recording::format() const { return impl_->seq.format; }
std::string Recording::scene() const { return impl_->seq.scene; }
std::string Recording::path() const { return impl_->seq.dir; }
bool Recording::has_images() const { return impl_->seq.format != "processed"; }
Intrinsics Recording::intrinsics() const { return from_io(impl_->seq.K); }
std::vector<std::string> Recording::warnings() const { return impl_->seq.warnings; }

std::string Recording::frame_name(size_t i) const {
  require(i < size(), "Recording::frame_name", "frame " + std::to_string(i) + " of " + std::to_string(size()));
  return impl_->seq.frames[i].name;
}

RecordedFrame Recording::frame(size_t i) const {
  require(i < size(), "Recording::frame", "frame " + std::to_string(i) + " of " + std::to_string(size()));
  require(has_images(), impl_->seq.dir.c_str(),
          "a processed recording has no images: push its frames with Session::push(recording, i)");
  const io::FrameFiles& files = impl_->seq.frames[i];
  io::RgbdImages images = io::read_images(files);
  RecordedFrame f;
  if (impl_->masks) {
    f.has_masks = true;
    const pipeline::MaskSet set = impl_->masks->masks_for(impl_->seq, i, images);
    const size_t plane = size_t(images.width) * size_t(images.height);
    f.num_masks = int(set.masks.size());
    f.masks.resize(plane * set.masks.size());
    for (size_t k = 0; k < set.masks.size(); ++k) {
      const cv::Mat m = set.masks[k].isContinuous() ? set.masks[k] : set.masks[k].clone();
      std::memcpy(f.masks.data() + k * plane, m.data, plane);
    }
  }
  f.name = files.name;
  f.width = images.width;
  f.height = images.height;
  f.color = std::move(images.rgb);
  f.depth = std::move(images.depth);
  f.depth_scale = impl_->seq.depth_scale;
  f.K = from_io(impl_->seq.K);
  f.pose = files.pose;
  if (!images.notice.empty()) f.notices.push_back(images.notice);
  return f;
}

}  // namespace esam
