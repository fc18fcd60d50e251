#pragma once
// Feeding a recording on disk to an OnlineSession: frame i is prepared by the front end (RGB-D layouts:
// images → points → superpoints with the chosen 2D mask source; processed layout: stored points and
// superpoints), timed per stage ("2D masks" apart from the rest of "prepare"), and pushed with its camera.
//
// With `overlap`, the host work of frame i+1 runs on a background thread while frame i is pushed (the
// network and the merge, on the device): decoding the images, and — when the mask source runs on the CPU —
// its 2D masks, the back-projection and the superpoints. A mask source on the device (SAM) is still called
// from the pushing thread, so only the decoding runs ahead. Every step is the same function of the frame
// index as without overlap, so the results are bit-identical; only the order in time changes.
#include <future>
#include <memory>
#include <optional>

#include "session/online_session.h"
#include "io/sequence.h"
#include "pipeline/mask_source.h"

namespace esam::session {

class SequenceFeeder {
 public:
  // masks: the 2D mask source for RGB-D layouts, borrowed for the feeder's lifetime (ignored, may be null,
  // for the processed layout).
  SequenceFeeder(const io::Sequence& seq, pipeline::MaskSource* masks, bool overlap = false);
  ~SequenceFeeder();
  SequenceFeeder(const SequenceFeeder&) = delete;
  SequenceFeeder& operator=(const SequenceFeeder&) = delete;

  size_t size() const { return seq_.frames.size(); }
  std::string mask_source_name() const;
  bool overlap() const { return overlap_; }
  // Prepares and pushes frame i (with overlap, then starts preparing frame i+1). Image, mask and
  // processed-file errors throw esam::Error naming the file, at the push of the frame they belong to;
  // a frame with a non-finite pose or too little depth comes back skipped with the reason.
  FrameResult push(OnlineSession& session, size_t i);
  // The prepared frame of the last push (for --dump).
  const pipeline::PreparedFrame& last_frame() const { return last_; }

 private:
  // Frame i as far as the background may take it: decoded images, or the whole prepared frame.
  struct Ahead {
    size_t index = 0;
    std::optional<io::RgbdImages> images;          // decoded only (a device mask source prepares the rest)
    std::optional<pipeline::PreparedFrame> frame;  // fully prepared
    std::vector<StageTime> stages;                 // the time each step took on the background thread
  };
  Ahead prepare_ahead(size_t i, const pipeline::FrameOptions& options) const;
  pipeline::PreparedFrame prepare_now(size_t i, const pipeline::FrameOptions& options, const io::RgbdImages* decoded,
                                      std::vector<StageTime>& stages) const;

  const io::Sequence& seq_;
  pipeline::MaskSource* masks_;
  bool overlap_;
  std::future<Ahead> next_;
  size_t next_index_ = 0;
  pipeline::PreparedFrame last_;
};

}  // namespace esam::session
