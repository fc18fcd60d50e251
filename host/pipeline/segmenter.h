#pragma once
// The built-in classical 2D segmenter for recordings without masks: Felzenszwalb–Huttenlocher graph
// segmentation (cv::ximgproc::segmentation::GraphSegmentation) on colour, then every segment is split
// into its connected parts where neighbouring pixels are joined only if both have depth and their depths
// agree (|Δz| ≤ max(depth_jump_m, depth_jump_rel · z)), so a segment never crosses a depth edge; pixels
// without depth belong to no mask; parts smaller than min_pixels are dropped. The colour segmentation
// runs on the image shrunk to at most max_width columns (the cost is in sorting the pixel graph's
// edges), its labels are scaled back by nearest neighbour, and the depth split runs at full resolution.
// Deterministic.
#include "pipeline/mask_source.h"

namespace esam::pipeline {

struct SegmenterOptions {
  int max_width = 320;           // colour segmentation resolution cap; 0 = full resolution
  double sigma = 0.5;            // Gaussian pre-smoothing of the working colour image (pixels)
  float k = 600.f;               // graph-segmentation scale: larger → larger segments
  int min_size = 100;            // graph-segmentation minimum component size (full-resolution pixels)
  double depth_jump_m = 0.05;    // absolute depth step that cuts (metres)
  double depth_jump_rel = 0.03;  // relative depth step that cuts (fraction of the nearer depth)
  int min_pixels = 0;            // smallest kept mask; 0 = max(64, width · height / 2000)
};

// The masks of one frame (depth in raw units, converted with depth_scale metres per unit). Masks are
// disjoint and ordered by their first pixel in row-major order.
MaskSet segment_rgbd(const io::RgbdImages& images, double depth_scale, const SegmenterOptions& options = {});

class SegmenterSource : public MaskSource {
 public:
  explicit SegmenterSource(SegmenterOptions options = {}) : options_(options) {}
  std::string name() const override { return "segmenter"; }
  MaskSet masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) override;

 private:
  SegmenterOptions options_;
};

}  // namespace esam::pipeline
