#pragma once
// Floating-point work of one frame, per stage, from the frame's sizes: exact (voxel, offset) pair counts
// for the sparse convolutions, closed forms for the dense parts. 2 FLOP per multiply-add.
#include <cstdint>
#include <string>
#include <vector>

#include "esam/model/config.h"

namespace esam::model {

struct ConvRecord {
  std::string stage;  // "backbone" or "adapters"
  uint64_t pairs = 0; // existing (output, input) pairs of the kernel map
  uint32_t cin = 0, cout = 0;
};

// Sizes of the last frame (filled by Model::forward; pair counts only when ModelOptions::count_flops).
struct FrameStats {
  int64_t points = 0, superpoints = 0, kept_candidates = 0, instances = 0;
  int64_t voxels[5] = {0, 0, 0, 0, 0};  // strides 1, 2, 4, 8, 16
  std::vector<ConvRecord> convs;
};

struct FrameFlops {
  double backbone = 0, adapters = 0, pooling = 0, decoder = 0, postprocess = 0;
  double total() const { return backbone + adapters + pooling + decoder + postprocess; }
};

FrameFlops frame_flops(const ModelConfig& cfg, const FrameStats& stats);

}  // namespace esam::model
