#include "model/frame_npy.h"

#include <algorithm>

#include "esam/error.h"
#include "model/npy.h"

namespace esam::model {

void write_frame_input(const std::string& dir, const FrameInput& f) {
  const size_t n = f.num_points();
  std::vector<float> pts(6 * n);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      pts[6 * i + c] = f.xyz[3 * i + c];
      pts[6 * i + 3 + c] = f.rgb[3 * i + c];
    }
  write_npy(dir + "/input_points.npy", pts.data(), {int64_t(n), 6});
  write_npy(dir + "/input_superpoints.npy", f.superpoints.data(), {int64_t(n)});
}

FrameInput read_frame_input(const std::string& dir) {
  const std::string points_path = dir + "/input_points.npy";
  const std::vector<float> p = read_npy(points_path).as_f32();
  FrameInput f;
  f.superpoints = read_npy(dir + "/input_superpoints.npy").as_i32();
  const size_t n = f.superpoints.size();
  require(p.size() == 6 * n, "read_frame_input",
          points_path + " holds " + std::to_string(p.size()) + " values, expected 6 per superpoint id (" +
              std::to_string(n) + ")");
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      f.xyz.push_back(p[6 * i + c]);
      f.rgb.push_back(p[6 * i + 3 + c]);
    }
  for (int32_t s : f.superpoints) f.num_superpoints = std::max(f.num_superpoints, s + 1);
  return f;
}

}  // namespace esam::model
