#include "io/rgbd.h"

#include <cmath>
#include <fstream>
#include <numeric>
#include <random>
#include <sstream>

#include "esam/error.h"

namespace esam::io {

std::vector<Pose> read_trajectory_log(const std::string& path) {
  std::ifstream f(path);
  if (!f) fail(path, "cannot open trajectory file");
  std::vector<Pose> poses;
  std::string header;
  while (std::getline(f, header)) {
    if (header.find_first_not_of(" \t\r") == std::string::npos) continue;
    Pose p;
    for (int r = 0; r < 4; ++r) {
      std::string line;
      if (!std::getline(f, line)) fail(path, "truncated matrix of frame " + std::to_string(poses.size()));
      std::istringstream ls(line);
      for (int c = 0; c < 4; ++c)
        if (!(ls >> p[size_t(r * 4 + c)]))
          fail(path, "bad number in row " + std::to_string(r) + " of frame " + std::to_string(poses.size()));
    }
    poses.push_back(p);
  }
  return poses;
}

PointCloud backproject(const uint16_t* depth, const uint8_t* rgb, int width, int height, const Intrinsics& K,
                       const Pose& T, double depth_scale, double max_depth_m) {
  PointCloud pc;
  pc.xyz.reserve(size_t(width) * height * 3);
  pc.rgb.reserve(size_t(width) * height * 3);
  pc.pixel.reserve(size_t(width) * height);
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const size_t pixel = size_t(v) * width + u;
      const uint16_t d = depth[pixel];
      if (d == 0) continue;
      const double z = d * depth_scale, x = (u - K.cx) / K.fx * z, y = (v - K.cy) / K.fy * z;
      if (z > max_depth_m) continue;
      for (int r = 0; r < 3; ++r)
        pc.xyz.push_back(float(T[r * 4] * x + T[r * 4 + 1] * y + T[r * 4 + 2] * z + T[r * 4 + 3]));
      for (int c = 0; c < 3; ++c) pc.rgb.push_back(rgb ? float(rgb[pixel * 3 + c]) : 0.f);
      pc.pixel.push_back(int32_t(pixel));
    }
  return pc;
}

std::vector<size_t> sample_indices(size_t m, size_t n, uint64_t seed) {
  if (m == 0) fail("sample_points", "the frame has no valid depth pixels");
  std::mt19937_64 rng(seed);
  std::vector<size_t> pick(n);
  if (m >= n) {
    std::vector<size_t> all(m);
    std::iota(all.begin(), all.end(), 0);
    for (size_t i = 0; i < n; ++i) std::swap(all[i], all[i + rng() % (m - i)]);  // partial Fisher–Yates
    std::copy(all.begin(), all.begin() + long(n), pick.begin());
  } else {
    for (auto& p : pick) p = rng() % m;
  }
  return pick;
}

PointCloud select_points(const PointCloud& cloud, const std::vector<size_t>& indices) {
  const bool pixels = !cloud.pixel.empty();
  require(!pixels || cloud.pixel.size() == cloud.size(), "select_points", "pixel count differs from point count");
  PointCloud out;
  out.xyz.reserve(3 * indices.size());
  out.rgb.reserve(3 * indices.size());
  for (size_t i : indices) {
    require(i < cloud.size(), "select_points", "index " + std::to_string(i) + " out of range");
    out.xyz.insert(out.xyz.end(), cloud.xyz.begin() + long(3 * i), cloud.xyz.begin() + long(3 * i + 3));
    out.rgb.insert(out.rgb.end(), cloud.rgb.begin() + long(3 * i), cloud.rgb.begin() + long(3 * i + 3));
    if (pixels) out.pixel.push_back(cloud.pixel[i]);
  }
  return out;
}

PointCloud sample_points(const PointCloud& cloud, size_t n, uint64_t seed) {
  return select_points(cloud, sample_indices(cloud.size(), n, seed));
}

}  // namespace esam::io
