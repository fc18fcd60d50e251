// The geometric rule of similarity_rules.h (CPU).
#include <algorithm>

#include "merge/similarity_rules.h"

namespace esam::merge {

double box_iou(const float* a, const float* b) {
  double overlap = 1, va = 1, vb = 1;
  for (int axis = 0; axis < 3; ++axis) {
    overlap *=
        std::max(0.0, std::min(double(a[3 + axis]), double(b[3 + axis])) - std::max(double(a[axis]), double(b[axis])));
    va *= double(a[3 + axis]) - a[axis];
    vb *= double(b[3 + axis]) - b[axis];
  }
  return overlap / std::max(va + vb - overlap, 1e-6);
}

template <class T>
size_t sorted_intersection_size(const std::vector<T>& a, const std::vector<T>& b) {
  const auto& small = a.size() <= b.size() ? a : b;
  const auto& large = a.size() <= b.size() ? b : a;
  // Walk the smaller list, galloping through the larger one with lower_bound from the last hit.
  size_t n = 0;
  auto from = large.begin();
  for (const T& v : small) {
    from = std::lower_bound(from, large.end(), v);
    if (from == large.end()) break;
    if (*from == v) ++n;
  }
  return n;
}
template size_t sorted_intersection_size(const std::vector<uint32_t>&, const std::vector<uint32_t>&);
template size_t sorted_intersection_size(const std::vector<uint64_t>&, const std::vector<uint64_t>&);

std::vector<float> geometric_similarity(const std::vector<MergedInstance>& prev,
                                        const std::vector<FrameObservation>& cur, double min_overlap,
                                        double box_margin) {
  const size_t M = prev.size(), K = cur.size();
  auto grown = [&](const std::array<float, 6>& b) {
    std::array<float, 6> g;
    for (int a = 0; a < 3; ++a)
      g[size_t(a)] = float(b[size_t(a)] - box_margin), g[size_t(a) + 3] = float(b[size_t(a) + 3] + box_margin);
    return g;
  };
  std::vector<std::array<float, 6>> P(M), Q(K);
  for (size_t m = 0; m < M; ++m) P[m] = grown(prev[m].box);
  for (size_t k = 0; k < K; ++k) Q[k] = grown(cur[k].box);
  std::vector<float> C(M * K, 0.0f);
  for (size_t m = 0; m < M; ++m)
    for (size_t k = 0; k < K; ++k) {
      const double iou = box_iou(P[m].data(), Q[k].data());
      if (iou <= 0) continue;  // disjoint boxes: no voxel can be shared either
      const size_t smaller = std::min(prev[m].cells.size(), cur[k].cells.size());
      if (smaller == 0) continue;
      const double o = double(sorted_intersection_size(prev[m].cells, cur[k].cells)) / double(smaller);
      if (o >= min_overlap) C[m * K + k] = float(o * iou);
    }
  return C;
}

}  // namespace esam::merge
