#include "session/geometric_segmenter.h"

#include <algorithm>
#include <limits>

#include "esam/error.h"

namespace esam::session {

model::FrameInstances GeometricSegmenter::segment(const model::FrameInput& frame) {
  const size_t N = frame.num_points();
  const int32_t M = frame.num_superpoints;
  require(frame.xyz.size() == 3 * N, "GeometricSegmenter", "xyz is not N × 3");
  require(M >= 0, "GeometricSegmenter", "negative superpoint count");
  std::vector<size_t> sizes(size_t(M), 0);
  for (size_t i = 0; i < N; ++i) {
    const int32_t s = frame.superpoints[i];
    if (s < 0 || s >= M)
      fail("GeometricSegmenter", "superpoint id " + std::to_string(s) + " of point " + std::to_string(i) +
                                     " outside [0, " + std::to_string(M) + ")");
    ++sizes[size_t(s)];
  }
  // Superpoints become instances in id order; instance_of[s] = -1 for the ones too small.
  std::vector<int32_t> instance_of(size_t(M), -1);
  int32_t K = 0;
  for (int32_t s = 0; s < M; ++s)
    if (sizes[size_t(s)] > options_.min_points) instance_of[size_t(s)] = K++;

  model::FrameInstances out;
  out.num_points = int32_t(N);
  out.masks.assign(size_t(K) * N, 0);
  out.scores.resize(size_t(K));
  out.labels.assign(size_t(K), 0);
  out.boxes.resize(size_t(K) * 6);
  const float inf = std::numeric_limits<float>::infinity();
  for (int32_t k = 0; k < K; ++k)
    for (int a = 0; a < 3; ++a) out.boxes[size_t(k) * 6 + a] = inf, out.boxes[size_t(k) * 6 + 3 + a] = -inf;
  for (size_t i = 0; i < N; ++i) {
    const int32_t k = instance_of[size_t(frame.superpoints[i])];
    if (k < 0) continue;
    out.masks[size_t(k) * N + i] = 1;
    float* box = &out.boxes[size_t(k) * 6];
    for (int a = 0; a < 3; ++a) {
      box[a] = std::min(box[a], frame.xyz[3 * i + a]);
      box[3 + a] = std::max(box[3 + a], frame.xyz[3 * i + a]);
    }
  }
  for (int32_t s = 0; s < M; ++s)
    if (instance_of[size_t(s)] >= 0) {
      const double n = double(sizes[size_t(s)]);
      out.scores[size_t(instance_of[size_t(s)])] = float(n / (n + options_.score_scale));
    }
  return out;
}

}  // namespace esam::session
