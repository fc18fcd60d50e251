#pragma once
// Feeding a recording on disk to an OnlineSession: frame i is prepared by the front end (RGB-D layouts:
// images → points → superpoints with the chosen 2D mask source; processed layout: stored points and
// superpoints), timed per stage ("2D masks" apart from the rest of "prepare"), and pushed with its camera.
#include <memory>

#include "session/online_session.h"
#include "io/sequence.h"
#include "pipeline/mask_source.h"

namespace esam::session {

class SequenceFeeder {
 public:
  // masks: the 2D mask source for RGB-D layouts, borrowed for the feeder's lifetime (ignored, may be null,
  // for the processed layout).
  SequenceFeeder(const io::Sequence& seq, pipeline::MaskSource* masks);
  ~SequenceFeeder();

  size_t size() const { return seq_.frames.size(); }
  std::string mask_source_name() const;
  // Prepares and pushes frame i. Image, mask and processed-file errors throw esam::Error naming the file;
  // a frame with a non-finite pose or too little depth comes back skipped with the reason.
  FrameResult push(OnlineSession& session, size_t i);
  // The prepared frame of the last push (for --dump).
  const pipeline::PreparedFrame& last_frame() const { return last_; }

 private:
  class TimedMasks;
  const io::Sequence& seq_;
  std::unique_ptr<TimedMasks> masks_;
  pipeline::PreparedFrame last_;
};

}  // namespace esam::session
