#include "output/scene.h"

#include <cmath>

#include "esam/error.h"

namespace esam::output {

std::vector<int32_t> point_owner(const Scene& scene) {
  std::vector<int32_t> owner(scene.num_points(), -1);
  for (size_t j = 0; j < scene.instances.size(); ++j)
    for (uint32_t p : scene.instances[j].points) {
      if (p >= owner.size())
        fail("point_owner", "instance " + std::to_string(scene.instances[j].id) + " has point " + std::to_string(p) +
                                " beyond the " + std::to_string(owner.size()) + " map points");
      if (owner[p] < 0) owner[p] = int32_t(j);
    }
  return owner;
}

std::array<uint8_t, 3> instance_color(size_t position) {
  // HSV with hue stepping by the golden ratio, two alternating saturation/value levels.
  const double h = std::fmod(0.13 + 0.618033988749895 * double(position), 1.0) * 6.0;
  const double s = position % 2 ? 0.65 : 0.9, v = position % 3 == 1 ? 0.8 : 0.98;
  const int i = int(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i) {
    case 0:
      r = v, g = t, b = p;
      break;
    case 1:
      r = q, g = v, b = p;
      break;
    case 2:
      r = p, g = v, b = t;
      break;
    case 3:
      r = p, g = q, b = v;
      break;
    case 4:
      r = t, g = p, b = v;
      break;
    default:
      r = v, g = p, b = q;
      break;
  }
  return {uint8_t(std::lround(r * 255)), uint8_t(std::lround(g * 255)), uint8_t(std::lround(b * 255))};
}

}  // namespace esam::output
