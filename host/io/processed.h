#pragma once
// ESAM's processed per-frame files (docs/inference.md §2.2): the points are already back-projected, sampled and in
// the world frame, and carry their superpoint ids — what the official evaluation feeds the network.
#include <cstdint>
#include <string>
#include <vector>

#include "io/rgbd.h"
#include "io/sequence.h"

namespace esam::io {

struct ProcessedFrame {
  PointCloud points;                 // N points, rgb 0–255 (no pixel indices)
  std::vector<int64_t> superpoints;  // N, as stored (not compacted)
  std::vector<int64_t> instance;     // N GT instance ids, empty when the recording has no instance_mask/
  std::vector<int64_t> semantic;     // N GT class ids, empty when the recording has no semantic_mask/
};

// Reads frame `frame` of a processed sequence. Throws esam::Error naming the file on: a missing or
// unreadable file, a points file whose size is not a multiple of 24 bytes (6 float32) or is empty, an
// int64 file whose size is not a multiple of 8, a point count that differs between points/ and
// super_points/ (or the optional masks), a non-finite coordinate or colour, a negative superpoint id.
ProcessedFrame read_processed_frame(const FrameFiles& frame);

}  // namespace esam::io
