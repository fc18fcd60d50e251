#include "ref/gather_ref.h"

namespace esam::ref {

std::vector<float> gather_rows(const std::vector<float>& src, size_t rows_src, size_t C,
                               const std::vector<int32_t>& idx) {
  std::vector<float> out(idx.size() * C, 0.f);
  for (size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0 || size_t(idx[i]) >= rows_src) continue;
    for (size_t c = 0; c < C; ++c) out[i * C + c] = src[size_t(idx[i]) * C + c];
  }
  return out;
}

std::vector<float> scatter_rows(const std::vector<float>& src, size_t C, const std::vector<int32_t>& idx,
                                std::vector<float> init) {
  const size_t rows_out = C ? init.size() / C : 0;
  for (size_t i = 0; i < idx.size(); ++i) {
    if (idx[i] < 0 || size_t(idx[i]) >= rows_out) continue;
    for (size_t c = 0; c < C; ++c) init[size_t(idx[i]) * C + c] = src[i * C + c];
  }
  return init;
}

}  // namespace esam::ref
