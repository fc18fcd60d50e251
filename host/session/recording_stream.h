#pragma once
// A recording on disk set up to stream through an online session, as `esam run` and `esam bench stream`
// run it: the sequence opened, the 2D mask source (mask files, the classical segmenter or SAM), the device
// when something needs it, the frame segmenter (warmed up), the session and the feeder.
#include <memory>
#include <string>

#include "io/sequence.h"
#include "session/online_session.h"
#include "session/run_recording.h"
#include "session/run_summary.h"
#include "session/sequence_frames.h"

namespace esam::session {

class RecordingStream {
 public:
  // Opens everything `options` names (out_dir and dump_dir are the caller's business); throws esam::Error
  // naming the file or option on bad input. Notices about the choices made (no weights: the geometric
  // baseline) go to stderr. `device`: a device to use instead of opening one (borrowed; options.device is
  // then ignored).
  explicit RecordingStream(const RunOptions& options, gpu::Context* device = nullptr);
  ~RecordingStream();
  RecordingStream(const RecordingStream&) = delete;
  RecordingStream& operator=(const RecordingStream&) = delete;

  size_t size() const { return feeder_->size(); }
  // Prepares and pushes frame i (0 ≤ i < size(), in order).
  FrameResult push(size_t i) { return feeder_->push(*session_, i); }

  OnlineSession& session() { return *session_; }
  const OnlineSession& session() const { return *session_; }
  const SequenceFeeder& feeder() const { return *feeder_; }
  const io::Sequence& sequence() const { return seq_; }
  // What ran, for summary.json (wall_s is the caller's to fill).
  RunInfo info() const;
  double warm_up_ms() const { return warm_up_ms_; }

 private:
  RunOptions options_;
  merge::MergeRule rule_;
  io::Sequence seq_;
  // The device outlives everything that holds its resources (SAM, the network, the session): declared first.
  std::unique_ptr<gpu::Context> ctx_;
  std::unique_ptr<pipeline::MaskSource> masks_;
  std::unique_ptr<OnlineSession> session_;
  std::unique_ptr<SequenceFeeder> feeder_;
  std::string device_;
  double warm_up_ms_ = 0;
};

}  // namespace esam::session
