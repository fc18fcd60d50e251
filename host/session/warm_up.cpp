#include "session/warm_up.h"

#include <map>
#include <random>
#include <tuple>

namespace esam::session {

model::FrameInput synthetic_room_frame(size_t num_points, uint64_t seed, float shift) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  model::FrameInput f;
  f.xyz.resize(3 * num_points);
  f.rgb.resize(3 * num_points);
  f.superpoints.resize(num_points);
  std::map<std::tuple<int, int, int>, int32_t> cells;
  for (size_t i = 0; i < num_points; ++i) {
    float x = 4 * u(rng), y = 4 * u(rng), z = 0;
    switch (i % 6) {
      case 0:
      case 1:
      case 2:
        break;  // floor
      case 3:
        y = 0, z = 2.5f * u(rng);
        break;  // wall y = 0
      case 4:
        x = 0, z = 2.5f * u(rng);
        break;    // wall x = 0
      default: {  // the top of one of four 0.6 m boxes
        const float cx = 1 + 2 * float(i / 6 % 2), cy = 1 + 2 * float(i / 12 % 2);
        x = cx + 0.6f * (u(rng) - 0.5f), y = cy + 0.6f * (u(rng) - 0.5f), z = 0.6f;
      }
    }
    f.xyz[3 * i] = x + shift, f.xyz[3 * i + 1] = y, f.xyz[3 * i + 2] = z;
    for (int c = 0; c < 3; ++c) f.rgb[3 * i + c] = 3 * u(rng) - 1.5f;
    const auto cell = std::make_tuple(int(x / 0.5f), int(y / 0.5f), int(z / 0.5f));
    auto it = cells.try_emplace(cell, int32_t(cells.size())).first;
    f.superpoints[i] = it->second;
  }
  // Ids in order of first appearance are contiguous 0..M−1.
  f.num_superpoints = int32_t(cells.size());
  return f;
}

}  // namespace esam::session
