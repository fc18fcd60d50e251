#pragma once
// Where the single-point prompts of the automatic mask generator go, in original image pixels.
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/mask_source.h"

namespace esam::sam {

// segment_anything's build_point_grid: n × n points at ((i + 0.5) / n, (j + 0.5) / n) in [0, 1]²,
// row by row (y outer, x inner). Throws esam::Error when n < 1.
std::vector<cv::Point2f> build_point_grid(int n);
// The grid scaled to a width × height image, as SAM's generator scales it: x · width, y · height.
std::vector<cv::Point2f> grid_prompts(int n, int width, int height);

struct SegmentPrompt {
  cv::Point2f point;  // a pixel index (u, v): SAM's prompt encoder adds the half-pixel itself
  int segment = -1;   // index into the segments
  int area = 0;       // the segment's pixels
};

struct SegmentPromptOptions {
  int min_area = 200;    // smaller segments get no prompt (pixels)
  int max_prompts = 64;  // cap: the largest segments win
};

// One prompt per segment of at least min_area pixels (e.g. the masks of pipeline/segmenter.h), at its
// most interior pixel: the maximum of the L2 distance to the nearest pixel outside the segment, the
// image border counting as outside (ties: first in row-major order). Ordered by area descending, ties by
// segment index; at most max_prompts.
std::vector<SegmentPrompt> segment_prompts(const pipeline::MaskSet& segments, const SegmentPromptOptions& options = {});

}  // namespace esam::sam
