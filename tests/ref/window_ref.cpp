#include "ref/window_ref.h"

namespace esam::ref {

std::vector<float> window_partition(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                    uint32_t win) {
  const uint32_t nh = (H + win - 1) / win, nw = (W + win - 1) / win;
  std::vector<float> out(size_t(B) * nh * nw * win * win * C, 0.f);
  for (uint32_t b = 0; b < B; ++b)
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t xx = 0; xx < W; ++xx)
        for (uint32_t c = 0; c < C; ++c) {
          const size_t w = (size_t(b) * nh + y / win) * nw + xx / win, t = (y % win) * win + xx % win;
          out[(w * win * win + t) * C + c] = x[((size_t(b) * H + y) * W + xx) * C + c];
        }
  return out;
}

std::vector<float> window_reverse(const std::vector<float>& windows, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                  uint32_t win, const std::vector<float>* residual) {
  const uint32_t nh = (H + win - 1) / win, nw = (W + win - 1) / win;
  std::vector<float> out(size_t(B) * H * W * C);
  for (uint32_t b = 0; b < B; ++b)
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t xx = 0; xx < W; ++xx)
        for (uint32_t c = 0; c < C; ++c) {
          const size_t w = (size_t(b) * nh + y / win) * nw + xx / win, t = (y % win) * win + xx % win;
          const size_t e = ((size_t(b) * H + y) * W + xx) * C + c;
          out[e] = windows[(w * win * win + t) * C + c] + (residual ? (*residual)[e] : 0.f);
        }
  return out;
}

std::vector<float> add_broadcast(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<float> out(a.size());
  for (size_t i = 0; i < a.size(); ++i) out[i] = a[i] + b[i % b.size()];
  return out;
}

}  // namespace esam::ref
