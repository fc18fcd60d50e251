#pragma once
// A synthetic static room for session tests: a 6 × 6 m floor, four walls and axis-aligned box objects
// (two of them identical and far apart), densely sampled once with a surface id per sample. A frame is
// what a camera circling the room sees: the samples within `radius` of a moving focus point, 20,000 of
// them drawn with a seeded splitmix64, each surface one superpoint (the ideal 2D masks).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <vector>

#include "esam/model/frame_io.h"
#include "pipeline/frame_input.h"
#include "test_rng.h"

namespace esam::test {

struct SyntheticRoom {
  struct Box {
    std::array<float, 6> aabb;
  };
  std::vector<Box> boxes;        // objects: surface ids 5 + index
  std::vector<float> xyz, rgb;   // dense samples
  std::vector<int32_t> surface;  // 0 floor, 1–4 walls, 5+ boxes
  int32_t num_surfaces = 5;

  explicit SyntheticRoom(uint64_t seed = 1, double samples_per_m2 = 4000) {
    boxes = {{{0.5f, 0.5f, 0, 1.0f, 0.9f, 0.45f}},
             {{4.5f, 4.6f, 0, 5.0f, 5.0f, 0.45f}},  // identical pair, far apart
             {{2.6f, 1.0f, 0, 3.4f, 1.5f, 0.7f}},
             {{1.0f, 3.5f, 0, 1.4f, 4.3f, 0.9f}},
             {{4.2f, 1.2f, 0, 4.8f, 1.6f, 0.35f}}};
    num_surfaces = 5 + int32_t(boxes.size());
    SplitMix64 rng{seed};
    auto patch = [&](int32_t id, int fixed_axis, float fixed, float a0, float a1, float b0, float b1) {
      const size_t n = size_t(std::max(1.0, (a1 - a0) * (b1 - b0) * samples_per_m2));
      for (size_t i = 0; i < n; ++i) {
        float p[3];
        const int ax_a = fixed_axis == 0 ? 1 : 0, ax_b = fixed_axis == 2 ? 1 : 2;
        p[fixed_axis] = fixed;
        p[ax_a] = rng.range(a0, a1);
        p[ax_b] = rng.range(b0, b1);
        xyz.insert(xyz.end(), p, p + 3);
        const float c = float(40 + (id * 37) % 200);
        rgb.insert(rgb.end(), {c, float(255 - c), float((id * 91) % 255)});
        surface.push_back(id);
      }
    };
    patch(0, 2, 0.0f, 0, 6, 0, 6);                                       // floor
    patch(1, 0, 0.0f, 0, 6, 0, 2.5f), patch(2, 0, 6.0f, 0, 6, 0, 2.5f);  // walls x = 0, 6
    patch(3, 1, 0.0f, 0, 6, 0, 2.5f), patch(4, 1, 6.0f, 0, 6, 0, 2.5f);  // walls y = 0, 6
    for (size_t b = 0; b < boxes.size(); ++b) {
      const auto& B = boxes[b].aabb;
      const int32_t id = 5 + int32_t(b);
      patch(id, 2, B[5], B[0], B[3], B[1], B[4]);  // top
      patch(id, 0, B[0], B[1], B[4], B[2], B[5]), patch(id, 0, B[3], B[1], B[4], B[2], B[5]);
      patch(id, 1, B[1], B[0], B[3], B[2], B[5]), patch(id, 1, B[4], B[0], B[3], B[2], B[5]);
    }
  }

  // Frame t: the focus walks a circle of radius 1.6 m around the room centre, 80 frames per turn.
  pipeline::PreparedFrame frame(size_t t, size_t n = 20000, double radius = 2.2, uint64_t seed = 7) const {
    const double a = 2 * M_PI * double(t) / 80.0;
    const double fx = 3 + 1.6 * std::cos(a), fy = 3 + 1.6 * std::sin(a);
    std::vector<size_t> visible;
    for (size_t i = 0; i < surface.size(); ++i) {
      const double dx = xyz[3 * i] - fx, dy = xyz[3 * i + 1] - fy;
      if (dx * dx + dy * dy < radius * radius) visible.push_back(i);
    }
    SplitMix64 rng{seed * 1000003 + t};
    pipeline::PreparedFrame f;
    f.index = t;
    f.name = std::to_string(t);
    std::map<int32_t, int32_t> compact;
    std::vector<int32_t> ids;
    for (size_t k = 0; k < n; ++k) {
      const size_t i = visible[rng.next() % visible.size()];
      f.input.xyz.insert(f.input.xyz.end(), &xyz[3 * i], &xyz[3 * i] + 3);
      f.rgb255.insert(f.rgb255.end(), &rgb[3 * i], &rgb[3 * i] + 3);
      ids.push_back(surface[i]);
      compact[surface[i]] = 0;
    }
    int32_t m = 0;
    for (auto& [id, c] : compact) c = m++;
    for (auto id : ids) f.input.superpoints.push_back(compact[id]);
    f.input.num_superpoints = m;
    f.input.rgb.resize(f.rgb255.size());
    model::normalize_colors(f.rgb255.data(), f.input.rgb.data(), n);
    f.valid_pixels = n;
    return f;
  }
};

}  // namespace esam::test
