#pragma once
// Naive CPU reference of the strided multi-head attention op (double accumulation, two-pass softmax).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

struct AttentionView {
  const std::vector<float>* data = nullptr;
  uint32_t off = 0, batch_stride = 0, row_stride = 0, head_stride = 0;
};

// Writes out[off + b·bs + i·rs + h·hs + d] for every (b, i, h, d) into `out` (other elements untouched):
// softmax_j(scale · q·k + bias[h, i, j]) · v.
void attention(const AttentionView& q, const AttentionView& k, const AttentionView& v, const AttentionView& out_view,
               std::vector<double>& out, uint32_t batch, uint32_t heads, uint32_t queries, uint32_t keys,
               uint32_t head_dim, double scale, const std::vector<float>* bias);

}  // namespace esam::ref
