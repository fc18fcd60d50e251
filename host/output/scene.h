#pragma once
// What a run hands to the writers: the scene map points (one per occupied 2 cm voxel) and the returned
// instances as sorted index lists into them (the run-directory format of docs/formats.md).
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "io/rgbd.h"

namespace esam::output {

struct SceneInstance {
  uint32_t id = 0;  // stable: the instance's registration index in the merger
  float score = 0;
  int32_t label = 0;
  std::vector<uint32_t> points;  // indices into Scene::points, sorted ascending, unique
  std::array<float, 6> aabb{};   // x1, y1, z1, x2, y2, z2 of its map points
  std::array<float, 6> box{};    // the merger's box (running mean of the observed corner boxes)
  uint32_t first_frame = 0, last_frame = 0;
  // Position in the model's output (the merger's returned view: registration order up to its cap, by
  // descending score above it); the evaluator visits predictions in this order, as ESAM's does.
  uint32_t model_order = 0;
};

struct Camera {
  io::Pose pose{};  // camera-to-world
  io::Intrinsics K;
  int width = 0, height = 0;
};

struct Scene {
  std::vector<float> points;                // P × 6: x, y, z (metres, world), r, g, b (0–255)
  std::vector<SceneInstance> instances;     // descending score (ties: smaller id first)
  std::optional<Camera> last_camera;        // the last processed RGB-D frame's camera (none for processed input)
  std::optional<std::array<double, 3>> up;  // world "up" for the top-down view (estimated from the cameras)
  std::optional<double> top_cut;            // heights (along up) above this are left out of the top-down view
  size_t num_points() const { return points.size() / 6; }
};

// For each map point the instance that shows it (the best-scoring instance containing it: the first in
// Scene::instances order), −1 when none. Returned values are positions in Scene::instances.
std::vector<int32_t> point_owner(const Scene& scene);

// A fixed, well-separated colour per instance position (golden-ratio hue walk), deterministic.
std::array<uint8_t, 3> instance_color(size_t position);

}  // namespace esam::output
