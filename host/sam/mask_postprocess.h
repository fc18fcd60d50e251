#pragma once
// Clean-up of full-resolution binary masks (CV_8UC1, non-zero = inside; results 0 / 255):
// SAM's remove_small_regions and an optional cut along depth discontinuities.
#include <opencv2/core.hpp>

namespace esam::sam {

enum class RegionMode { holes, islands };

// As segment_anything's remove_small_regions (8-connected components): `holes` fills every connected
// part of the mask's complement smaller than area_threshold pixels (the image border is no barrier:
// a small background part touching it is filled too, as in SAM); `islands` drops every connected part
// of the mask smaller than area_threshold, keeping the largest when all are smaller. Returns whether the
// mask changed.
bool remove_small_regions(cv::Mat& mask, int area_threshold, RegionMode mode);

struct DepthCutOptions {
  double abs_mm = 50;  // a depth step larger than max(abs_mm, rel · nearer depth) between 4-neighbours cuts
  double rel = 0.03;
};

// Splits the mask where 4-neighbours both have depth (uint16 mm, CV_16UC1, 0 = invalid) and differ by
// more than the threshold, and keeps one 4-connected part of the valid-depth pixels: the one holding
// the seed pixel (when it is inside the mask with depth), else the largest (ties: first in row-major
// order). Mask pixels without depth are kept when they connect to that part through pixels without
// depth (e.g. the sensor's hole rim along the edge itself), dropped otherwise. A mask with no valid
// depth is left unchanged. Returns whether the mask changed.
bool cut_at_depth_edges(cv::Mat& mask, const cv::Mat& depth_mm, cv::Point seed, const DepthCutOptions& options = {});

}  // namespace esam::sam
