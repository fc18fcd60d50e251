#pragma once
// Posed RGB-D frames → world-frame point clouds (spec §2.1 step 4–5): the back-projection and seeded
// sampling shared by the benchmark and the online pipeline.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace esam::io {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

using Pose = std::array<double, 16>;  // 4×4 camera-to-world, row-major

struct PointCloud {
  std::vector<float> xyz;  // N×3, metres, world frame
  std::vector<float> rgb;  // N×3, 0–255
  size_t size() const { return xyz.size() / 3; }
};

// Open3D / Redwood trajectory.log: per frame a "i j n" line and a 4×4 matrix. Throws on malformed input.
std::vector<Pose> read_trajectory_log(const std::string& path);

// Pixels with depth > 0 (u = column, v = row, no +0.5): z = depth · depth_scale (metres per unit),
// p = pose · (K⁻¹ [u v 1]ᵀ z). `depth` is uint16 W×H, `rgb` 8-bit RGB W×H×3 (may be empty).
PointCloud backproject(const uint16_t* depth, const uint8_t* rgb, int width, int height, const Intrinsics& K,
                       const Pose& pose, double depth_scale);

// Exactly n points: uniform without replacement when the cloud has ≥ n, else with replacement.
PointCloud sample_points(const PointCloud& cloud, size_t n, uint64_t seed);

}  // namespace esam::io
