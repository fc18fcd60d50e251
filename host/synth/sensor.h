#pragma once
// RGB-D sensor model (evaluation notes §5.3): axial depth noise growing with distance, holes at grazing
// incidence and on a rim at depth discontinuities, speckle dropout, a range limit, millimetre
// quantisation; colour noise and a per-frame exposure gain. Noise is a stateless hash of (frame seed,
// pixel), so results do not depend on the thread count.
#include <cstdint>
#include <vector>

#include "synth/raycast.h"

namespace esam::synth {

struct SensorModel {
  double min_range = 0.2, max_range = 4.5;  // metres; outside → 0 (no depth)
  double grazing_deg = 75;                  // incidence angle above which the sensor returns nothing
  double edge_jump = 0.04;                  // a neighbour this much nearer (metres, plus 2 % of z) is an edge
  int edge_rim = 2;                         // rim half-width in pixels: always 1 px, the outer pixels at 50 %
  double dropout = 0.01;                    // speckle dropout probability
  double noise_scale = 1;                   // × σ(z); the noise is clamped to ±3σ
  double color_sigma = 2.5;                 // colour noise, grey levels
  double exposure_sigma = 0.08;             // per-frame gain ~ 1 + N(0, σ), clamped to [0.75, 1.25]
};

// Kinect-style axial noise σ(z) = 0.0012 + 0.0019 (z − 0.4)² metres.
double depth_sigma(double z);

struct SensorFrame {
  std::vector<uint16_t> depth_mm;  // 0 = no depth
  std::vector<uint8_t> rgb;        // 8-bit RGB
  double exposure = 1;
};

SensorFrame apply_sensor(const RenderedFrame& frame, const SensorModel& model, uint64_t frame_seed);

}  // namespace esam::synth
