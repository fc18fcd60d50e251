#pragma once
// Floating-point work of one frame, per stage, from the frame's sizes (FrameStats, esam/model/model.h): exact
// (voxel, offset) pair counts for the sparse convolutions, closed forms for the dense parts. 2 FLOP per
// multiply-add.
#include "esam/model/config.h"
#include "esam/model/model.h"

namespace esam::model {

struct FrameFlops {
  double backbone = 0, adapters = 0, pooling = 0, decoder = 0, postprocess = 0;
  double total() const { return backbone + adapters + pooling + decoder + postprocess; }
};

FrameFlops frame_flops(const ModelConfig& cfg, const FrameStats& stats);

}  // namespace esam::model
