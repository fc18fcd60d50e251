#pragma once
// What the per-frame network consumes and produces (docs/inference.md §2.3, §6): the contract between the online
// session (host/session) and a frame segmenter (the learned model or the geometric baseline).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::model {

// ESAM's colour normalisation (docs/inference.md §2.3): c' = (c − mean) / std per channel, c in 0–255.
inline constexpr std::array<double, 3> kColorMean{121.87247106275309, 109.73306679373762, 95.614771986258};
inline constexpr std::array<double, 3> kColorStd{72.27912483750035, 70.2937017925937, 68.89837699573124};

inline void normalize_colors(const float* rgb255, float* out, size_t n) {
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) out[3 * i + c] = float((double(rgb255[3 * i + c]) - kColorMean[c]) / kColorStd[c]);
}

// One frame's points as the network sees them.
struct FrameInput {
  std::vector<float> xyz;            // N×3, metres, world frame
  std::vector<float> rgb;            // N×3, normalised colour (normalize_colors)
  std::vector<int32_t> superpoints;  // N, contiguous ids 0..M−1
  int32_t num_superpoints = 0;       // M
  size_t frame_index = 0;            // position in the stream (names the frame's stage dumps)
  size_t num_points() const { return superpoints.size(); }
};

// The frame's instances kept after post-processing (docs/inference.md §6), ready for merging.
struct FrameInstances {
  int32_t num_points = 0;                // N: width of each mask
  int32_t merge_dim = 0, query_dim = 0;  // 0 when the segmenter has no merge head / queries
  std::vector<uint8_t> masks;            // K×N, 0 or 1
  std::vector<float> scores;             // K
  std::vector<int32_t> labels;           // K (0 in class-agnostic models)
  std::vector<float> boxes;              // K×6 corners x1, y1, z1, x2, y2, z2 (world, axis-aligned)
  std::vector<float> merge_features;     // K×merge_dim, unit length
  std::vector<float> queries;            // K×query_dim (object queries after the output norm)
  size_t size() const { return scores.size(); }
};

}  // namespace esam::model
