#pragma once
// `esam synth` settings: the presets (small / default / fast) and the overrides a user can give.
#include <cstdint>
#include <optional>
#include <string>

#include "io/rgbd.h"
#include "synth/sensor.h"

namespace esam::synth {

constexpr int kGeneratorVersion = 1;  // bump whenever the output for a seed changes

struct SynthOptions {
  std::string out;
  uint64_t seed = 0;
  std::string preset = "default";
  int frames = 60;
  int width = 640, height = 480;
  double pose_noise = 0;       // metres of input-pose drift (0: input poses = true poses)
  bool fast = false;           // jerky trajectory and motion-blur-like depth dropout
  int laps = 1;                // times the trajectory walks its path, back and forth (long revisiting streams)
  bool force = false;          // overwrite a non-empty --out
  double mesh_spacing = 0.02;  // metres between mesh vertices
  double segment_size = 0.25;  // metres: size of the planar segments of gt/segments.json
  SensorModel sensor;
};

struct SynthOverrides {
  std::optional<int> frames;
  std::optional<std::string> size;  // "WxH"
  std::optional<double> pose_noise;
  std::optional<int> laps;
};

// Preset defaults plus overrides; throws esam::Error on an unknown preset, frames < 1, a malformed or
// out-of-range size (16..4096 per side), negative or non-finite pose noise.
SynthOptions resolve_options(const std::string& preset, const SynthOverrides& overrides);

// "WxH" → (W, H); throws esam::Error naming the flag on anything else.
std::pair<int, int> parse_size(const std::string& text);

// ScanNet's fixed pinhole (fx = fy = 577.870605, cx = 319.5, cy = 239.5 at 640×480) scaled to W×H.
io::Intrinsics scaled_intrinsics(int width, int height);

}  // namespace esam::synth
