// The geometric rule of similarity_rules.h (CPU).
#include <algorithm>

#include "merge/similarity_rules.h"

namespace esam::merge {

double box_iou(const float* a, const float* b) {
  double overlap = 1, va = 1, vb = 1;
  for (int axis = 0; axis < 3; ++axis) {
    overlap *= std::max(0.0, std::min(double(a[3 + axis]), double(b[3 + axis])) - std::max(double(a[axis]), double(b[axis])));
    va *= double(a[3 + axis]) - a[axis];
    vb *= double(b[3 + axis]) - b[axis];
  }
  return overlap / std::max(va + vb - overlap, 1e-6);
}

size_t sorted_intersection_size(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b) {
  const auto& small = a.size() <= b.size() ? a : b;
  const auto& large = a.size() <= b.size() ? b : a;
  // Walk the smaller list, galloping through the larger one with lower_bound from the last hit.
  size_t n = 0;
  auto from = large.begin();
  for (uint32_t v : small) {
    from = std::lower_bound(from, large.end(), v);
    if (from == large.end()) break;
    if (*from == v) ++n;
  }
  return n;
}

std::vector<float> geometric_similarity(const std::vector<MergedInstance>& prev,
                                        const std::vector<FrameObservation>& cur, double min_overlap) {
  const size_t M = prev.size(), K = cur.size();
  std::vector<float> C(M * K, 0.0f);
  for (size_t m = 0; m < M; ++m)
    for (size_t k = 0; k < K; ++k) {
      const double iou = box_iou(prev[m].box.data(), cur[k].box.data());
      if (iou <= 0) continue;  // disjoint boxes: no voxel can be shared either
      const size_t smaller = std::min(prev[m].voxels.size(), cur[k].voxels.size());
      if (smaller == 0) continue;
      const double o = double(sorted_intersection_size(prev[m].voxels, cur[k].voxels)) / double(smaller);
      if (o >= min_overlap) C[m * K + k] = float(o * iou);
    }
  return C;
}

}  // namespace esam::merge
