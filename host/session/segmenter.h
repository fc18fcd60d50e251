#pragma once
// What turns one frame's points into 3-D instances for the online merger: the learned ESAM network
// (session/learned_segmenter.h: the model of docs/inference.md §3–§6 and §7.1) or the training-free geometric baseline.
#include <string>
#include <utility>
#include <vector>

#include "esam/model/frame_io.h"

namespace esam::session {

class FrameSegmenter {
 public:
  virtual ~FrameSegmenter() = default;
  virtual std::string name() const = 0;
  // The frame's kept instances (docs/inference.md §6 step 8): masks over the frame's N points, scores, labels,
  // corner boxes, and merge features / queries where the segmenter has them (merge_dim > 0 is required
  // by the learned merging rule).
  virtual model::FrameInstances segment(const model::FrameInput& frame) = 0;
  // Starts a new sequence (the model clears its adapter memory, docs/inference.md §3.4).
  virtual void reset() {}
  // Builds what the first frame of num_points points would build (pipelines), before the stream starts;
  // leaves no trace in the results. Returns the milliseconds it took (0: nothing to warm up).
  virtual double warm_up(size_t /*num_points*/) { return 0; }
  // Wall time of the last segment() call split into the segmenter's own stages (empty: not split).
  virtual std::vector<std::pair<std::string, double>> last_stage_times() const { return {}; }
};

}  // namespace esam::session
