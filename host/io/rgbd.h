#pragma once
// Posed RGB-D frames → world-frame point clouds (docs/inference.md §2.1): the back-projection and seeded
// sampling shared by the benchmark and the online pipeline.
#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace esam::io {

struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

using Pose = std::array<double, 16>;  // 4×4 camera-to-world, row-major

struct PointCloud {
  std::vector<float> xyz;      // N×3, metres, world frame
  std::vector<float> rgb;      // N×3, 0–255
  std::vector<int32_t> pixel;  // N: v · width + u of the pixel each point came from (empty when unknown)
  size_t size() const { return xyz.size() / 3; }
};

inline constexpr double kNoMaxDepth = std::numeric_limits<double>::infinity();

// Open3D / Redwood trajectory.log: per frame a "i j n" line and a 4×4 matrix. Throws on malformed input.
std::vector<Pose> read_trajectory_log(const std::string& path);

// Pixels with depth > 0 (u = column, v = row, no +0.5): z = depth · depth_scale (metres per unit),
// p = pose · (K⁻¹ [u v 1]ᵀ z), in row-major pixel order; each point records its pixel index. `depth` is
// uint16 W×H, `rgb` 8-bit RGB W×H×3 (may be null: colour 0). Pixels with z > max_depth_m are dropped
// (ESAM has no such cut: the default keeps everything).
PointCloud backproject(const uint16_t* depth, const uint8_t* rgb, int width, int height, const Intrinsics& K,
                       const Pose& pose, double depth_scale, double max_depth_m = kNoMaxDepth);

// n indices into [0, m): uniform without replacement (partial Fisher–Yates) when m ≥ n, else with
// replacement. Deterministic per seed (std::mt19937_64, whose output the standard fixes). m must be > 0.
std::vector<size_t> sample_indices(size_t m, size_t n, uint64_t seed);

// The points at `indices` (xyz, rgb and pixel, when the cloud has pixels).
PointCloud select_points(const PointCloud& cloud, const std::vector<size_t>& indices);

// Exactly n points: select_points(cloud, sample_indices(cloud.size(), n, seed)).
PointCloud sample_points(const PointCloud& cloud, size_t n, uint64_t seed);

}  // namespace esam::io
