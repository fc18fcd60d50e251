#include "synth/options.h"

#include <cmath>

#include "esam/error.h"

namespace esam::synth {

std::pair<int, int> parse_size(const std::string& text) {
  const size_t x = text.find('x');
  const auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 5 || s.find_first_not_of("0123456789") != std::string::npos)
      fail("esam synth --size", "expected WxH (e.g. 640x480), got '" + text + "'");
    return std::stoi(s);
  };
  if (x == std::string::npos) fail("esam synth --size", "expected WxH (e.g. 640x480), got '" + text + "'");
  const int w = number(text.substr(0, x)), h = number(text.substr(x + 1));
  require(w >= 16 && h >= 16 && w <= 4096 && h <= 4096, "esam synth --size",
          "each side must be 16..4096 pixels, got '" + text + "'");
  return {w, h};
}

io::Intrinsics scaled_intrinsics(int width, int height) {
  const double sx = width / 640.0, sy = height / 480.0;
  return {577.870605 * sx, 577.870605 * sy, (319.5 + 0.5) * sx - 0.5, (239.5 + 0.5) * sy - 0.5};
}

SynthOptions resolve_options(const std::string& preset, const SynthOverrides& o) {
  SynthOptions s;
  s.preset = preset;
  if (preset == "small") {
    s.width = 320, s.height = 240, s.frames = 8;
  } else if (preset == "fast") {
    s.fast = true;
    s.sensor.edge_rim = 4, s.sensor.dropout = 0.03;  // motion-blur-like: wider rims, more speckle
  } else if (preset != "default") {
    fail("esam synth --preset", "unknown preset '" + preset + "' (small, default, fast)");
  }
  if (o.frames) {
    require(*o.frames >= 1, "esam synth --frames", "must be at least 1, got " + std::to_string(*o.frames));
    require(*o.frames <= 100000, "esam synth --frames", "at most 100000, got " + std::to_string(*o.frames));
    s.frames = *o.frames;
  }
  if (o.size) std::tie(s.width, s.height) = parse_size(*o.size);
  if (o.laps) {
    require(*o.laps >= 1 && *o.laps <= 1000, "esam synth --laps", "must be 1..1000, got " + std::to_string(*o.laps));
    require(*o.laps <= s.frames, "esam synth --laps",
            "needs at least one frame per lap (" + std::to_string(s.frames) + " frames, " + std::to_string(*o.laps) +
                " laps)");
    s.laps = *o.laps;
  }
  if (o.pose_noise) {
    require(std::isfinite(*o.pose_noise) && *o.pose_noise >= 0 && *o.pose_noise <= 1, "esam synth --pose-noise",
            "must be 0..1 metres, got " + std::to_string(*o.pose_noise));
    s.pose_noise = *o.pose_noise;
  }
  return s;
}

}  // namespace esam::synth
