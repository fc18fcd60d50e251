#include "synth/sensor.h"

#include <algorithm>
#include <cmath>

#include "synth/rng.h"

namespace esam::synth {

double depth_sigma(double z) { return 0.0012 + 0.0019 * (z - 0.4) * (z - 0.4); }

namespace {

// Distance (in pixels, Chebyshev) to the nearest pixel that is markedly nearer than this one, up to
// `rim`; rim + 1 when none. Only the far side of a discontinuity loses depth, as on real sensors.
int distance_to_near_edge(const RenderedFrame& f, int u, int v, const SensorModel& m) {
  const float z = f.depth[size_t(v) * f.width + u];
  int best = m.edge_rim + 1;
  for (int dv = -m.edge_rim; dv <= m.edge_rim; ++dv)
    for (int du = -m.edge_rim; du <= m.edge_rim; ++du) {
      const int x = u + du, y = v + dv, r = std::max(std::abs(du), std::abs(dv));
      if (r == 0 || r >= best || x < 0 || y < 0 || x >= f.width || y >= f.height) continue;
      const float zn = f.depth[size_t(y) * f.width + x];
      if (zn > 0 && z - zn > m.edge_jump + 0.02 * z) best = r;
    }
  return best;
}

}  // namespace

SensorFrame apply_sensor(const RenderedFrame& f, const SensorModel& m, uint64_t frame_seed) {
  SensorFrame out;
  const size_t n = size_t(f.width) * f.height;
  out.depth_mm.assign(n, 0);
  out.rgb.assign(n * 3, 0);
  Rng frame_rng(hash_combine(frame_seed, 0xE7905E));
  out.exposure = std::clamp(1 + m.exposure_sigma * frame_rng.normal(), 0.75, 1.25);
  const double cos_grazing = std::cos(m.grazing_deg * 3.14159265358979323846 / 180);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < f.height; ++v)
    for (int u = 0; u < f.width; ++u) {
      const size_t i = size_t(v) * f.width + u;
      Rng rng(hash_combine(frame_seed, i));
      const auto [n0, n1] = rng.normal_pair();
      const auto [n2, n3] = rng.normal_pair();
      const double colour_noise[3] = {n0, n1, n2};
      for (int c = 0; c < 3; ++c) {
        const double val = 255 * out.exposure * f.rgb[3 * i + c] + m.color_sigma * colour_noise[c];
        out.rgb[3 * i + c] = uint8_t(std::clamp(std::lround(val), 0l, 255l));
      }
      const double z = f.depth[i];
      const double noise = std::clamp(n3, -3.0, 3.0) * m.noise_scale * depth_sigma(z);
      const bool drop = rng.chance(m.dropout);
      const bool outer_rim_drop = rng.chance(0.5);
      if (z <= 0 || drop || f.cos_incidence[i] < cos_grazing) continue;
      const int edge = distance_to_near_edge(f, u, v, m);
      if (edge <= 1 || (edge <= m.edge_rim && outer_rim_drop)) continue;
      const double zn = z + noise;
      if (zn < m.min_range || zn > m.max_range) continue;
      out.depth_mm[i] = uint16_t(std::lround(zn * 1000));
    }
  return out;
}

}  // namespace esam::synth
