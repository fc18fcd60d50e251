#pragma once
// Fake 2D mask sources ("SAM emulator", evaluation notes §5.5) computed from a frame's ground truth:
//   oracle        exactly the visible thing instances and the visible stuff classes, one mask each;
//   sam-like      part masks instead of wholes, part-and-whole nesting, merged touching neighbours,
//                 ±px boundary erosion/dilation, bleeding across depth edges, misses, stuff masks per
//                 surface, occasional false-alarm blobs on stuff;
//   fastsam-like  coarser: more merges and misses, fewer parts, blobby boundaries (down/up-sampling).
// Masks come in a random order per frame; nothing links masks across frames.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "synth/ground_truth.h"

namespace esam::synth {

struct MaskPreset {
  std::string name;
  bool oracle = false;
  double p_miss = 0;    // drop an instance's masks at random
  double min_area = 0;  // fraction of the image: smaller masks are dropped
  double p_part = 0;    // emit part masks instead of the whole (objects with ≥ 2 visible parts)
  double p_nest = 0;    // ... and also the whole
  double p_merge = 0;   // one mask over an instance and its touching neighbour
  int boundary_px = 0;  // erode or dilate by a uniform radius in [−boundary_px, boundary_px]
  double p_bleed = 0;   // grow across depth edges onto the background by bleed_px
  int bleed_px = 0;
  int blob_factor = 1;       // > 1: downsample and upsample by this factor (blobby boundaries)
  double p_stuff = 0;        // emit a stuff surface (a wall, the floor, the ceiling)
  double p_false_alarm = 0;  // per frame: one blob on a stuff surface
};

// "oracle", "sam-like", "fastsam-like"; throws esam::Error on another name.
MaskPreset mask_preset(const std::string& name);
const std::vector<std::string>& mask_preset_names();

// Binary masks (CV_8UC1, 0 or 255, the frame's size); deterministic for a seed.
std::vector<cv::Mat> fake_sam_masks(const GtFrame& gt, const MaskPreset& preset, uint64_t seed);

}  // namespace esam::synth
