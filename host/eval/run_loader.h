#pragma once
// Reader of an `esam run --out DIR` result directory (formats in docs/formats.md):
//   points.bin           float32 P×6 (x, y, z, r, g, b): the scene map points
//   instance_points.bin  uint32: each instance's point indices, sorted ascending, instance j at
//                        [offset_j, offset_j + num_points_j)
//   instances.json       {"format": "esam-vk-instances", "version": 1, "num_points": P, "points_file",
//                         "instance_points_file", "instances": [{"id", "score", "label", "num_points",
//                         "offset", "aabb": [6], "first_frame", "last_frame", "model_order"}]}, descending
//                         score; "model_order" (written since the evaluator follows the model's order; absent
//                         in older files) is the instance's position in the model's output: the merger's
//                         returned view, registration order up to its cap, by descending score above it
#include <cstdint>
#include <string>
#include <vector>

#include "eval/instance_ap.h"

namespace esam::eval {

struct RunResult {
  std::string dir;
  std::vector<float> points_xyz;        // P×3, xyz of points.bin (colour dropped)
  std::vector<Prediction> predictions;  // masks as point-index lists into points_xyz, JSON order
  std::vector<int64_t> instance_ids;    // the "id" of each prediction
  // Each prediction's position in the model's output (a permutation of 0..n-1): "model_order", or the
  // JSON position when the file has none (model_order_given false).
  std::vector<uint32_t> model_order;
  bool model_order_given = false;
  bool partial = false;  // summary.json says the run was stopped before its last frame
  size_t num_points() const { return points_xyz.size() / 3; }
};

// The predictions in the model's output order (the order the evaluator visits them in).
std::vector<Prediction> predictions_in_model_order(const RunResult& run);

// Throws esam::Error naming the file on: a missing file, a .bin whose length is not a whole number of
// rows, bad JSON or a wrong format tag / version, a missing or mistyped key (naming the instance),
// num_points differing from points.bin, an instance range outside instance_points.bin or ranges that
// do not account for the whole file, point indices out of range or not strictly ascending, a
// non-finite score, scores not in descending order, repeated instance ids, "model_order" on some
// instances but not others, out of range or repeated.
RunResult load_run(const std::string& dir);

}  // namespace esam::eval
