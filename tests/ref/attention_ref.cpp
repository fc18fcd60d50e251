#include "ref/attention_ref.h"

#include <algorithm>
#include <cmath>

namespace esam::ref {

void attention(const AttentionView& q, const AttentionView& k, const AttentionView& v, const AttentionView& o,
               std::vector<double>& out, uint32_t batch, uint32_t heads, uint32_t queries, uint32_t keys,
               uint32_t head_dim, double scale, const std::vector<float>* bias) {
  auto at = [](const AttentionView& x, uint32_t b, uint32_t i, uint32_t h) {
    return size_t(x.off) + size_t(b) * x.batch_stride + size_t(i) * x.row_stride + size_t(h) * x.head_stride;
  };
  std::vector<double> s(keys);
  for (uint32_t b = 0; b < batch; ++b)
    for (uint32_t h = 0; h < heads; ++h)
      for (uint32_t i = 0; i < queries; ++i) {
        double mx = -INFINITY;
        for (uint32_t j = 0; j < keys; ++j) {
          double d = 0;
          for (uint32_t c = 0; c < head_dim; ++c)
            d += double((*q.data)[at(q, b, i, h) + c]) * (*k.data)[at(k, b, j, h) + c];
          s[j] = scale * d + (bias ? (*bias)[(size_t(h) * queries + i) * keys + j] : 0.0);
          mx = std::max(mx, s[j]);
        }
        double sum = 0;
        for (uint32_t j = 0; j < keys; ++j) sum += (s[j] = std::exp(s[j] - mx));
        for (uint32_t c = 0; c < head_dim; ++c) {
          double acc = 0;
          for (uint32_t j = 0; j < keys; ++j) acc += s[j] * (*v.data)[at(v, b, j, h) + c];
          out[at(o, b, i, h) + c] = acc / sum;
        }
      }
}

}  // namespace esam::ref
