#include "ref/segment_ref.h"

#include <algorithm>
#include <cstddef>

namespace esam::ref {

std::vector<double> segment_reduce(const std::vector<float>& values, const std::vector<int64_t>& ids, uint32_t C,
                                   uint32_t S, uint32_t op) {
  std::vector<double> out(size_t(S) * C, 0.0);
  std::vector<size_t> count(S, 0);
  for (size_t i = 0; i < ids.size(); ++i) {
    if (ids[i] < 0 || ids[i] >= int64_t(S)) continue;
    const size_t s = size_t(ids[i]);
    for (uint32_t c = 0; c < C; ++c) {
      const double v = values[i * C + c];
      double& o = out[s * C + c];
      o = op == 2 ? (count[s] == 0 ? v : std::max(o, v)) : o + v;
    }
    count[s]++;
  }
  if (op == 1)
    for (uint32_t s = 0; s < S; ++s)
      for (uint32_t c = 0; c < C && count[s]; ++c) out[size_t(s) * C + c] /= double(count[s]);
  return out;
}

}  // namespace esam::ref
