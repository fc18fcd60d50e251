#include "ref/conv2d_ref.h"

#include <algorithm>

#include "ref/gemm_ref.h"

namespace esam::ref {

namespace {
double epilogue(double v, uint32_t epi) { return epi == 1 ? std::max(v, 0.0) : epi == 2 ? gelu(v) : v; }
uint32_t out_size(uint32_t in, uint32_t k, uint32_t pad, uint32_t stride) {
  const int64_t span = int64_t(in) + 2 * int64_t(pad) - int64_t(k);
  return span < 0 ? 0 : uint32_t(span / stride + 1);
}
}  // namespace

std::vector<double> conv2d_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t Cin,
                                const std::vector<float>& w, uint32_t Cout, uint32_t kh, uint32_t kw,
                                const std::vector<float>* bias, uint32_t stride, uint32_t pad, uint32_t epi) {
  const uint32_t Ho = out_size(H, kh, pad, stride), Wo = out_size(W, kw, pad, stride);
  std::vector<double> out(size_t(B) * Ho * Wo * Cout);
  for (uint32_t b = 0; b < B; ++b)
    for (uint32_t oy = 0; oy < Ho; ++oy)
      for (uint32_t ox = 0; ox < Wo; ++ox)
        for (uint32_t co = 0; co < Cout; ++co) {
          double s = bias ? (*bias)[co] : 0.0;
          for (uint32_t ci = 0; ci < Cin; ++ci)
            for (uint32_t ky = 0; ky < kh; ++ky)
              for (uint32_t kx = 0; kx < kw; ++kx) {
                const int64_t iy = int64_t(oy) * stride + ky - pad, ix = int64_t(ox) * stride + kx - pad;
                if (iy < 0 || iy >= H || ix < 0 || ix >= W) continue;
                s += double(x[((size_t(b) * H + iy) * W + ix) * Cin + ci]) *
                     w[((size_t(co) * Cin + ci) * kh + ky) * kw + kx];
              }
          out[((size_t(b) * Ho + oy) * Wo + ox) * Cout + co] = epilogue(s, epi);
        }
  return out;
}

std::vector<double> depthwise_conv2d_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                          const std::vector<float>& w, uint32_t kh, uint32_t kw,
                                          const std::vector<float>* bias, uint32_t stride, uint32_t pad, uint32_t epi) {
  const uint32_t Ho = out_size(H, kh, pad, stride), Wo = out_size(W, kw, pad, stride);
  std::vector<double> out(size_t(B) * Ho * Wo * C);
  for (uint32_t b = 0; b < B; ++b)
    for (uint32_t oy = 0; oy < Ho; ++oy)
      for (uint32_t ox = 0; ox < Wo; ++ox)
        for (uint32_t c = 0; c < C; ++c) {
          double s = bias ? (*bias)[c] : 0.0;
          for (uint32_t ky = 0; ky < kh; ++ky)
            for (uint32_t kx = 0; kx < kw; ++kx) {
              const int64_t iy = int64_t(oy) * stride + ky - pad, ix = int64_t(ox) * stride + kx - pad;
              if (iy < 0 || iy >= H || ix < 0 || ix >= W) continue;
              s += double(x[((size_t(b) * H + iy) * W + ix) * C + c]) * w[(size_t(c) * kh + ky) * kw + kx];
            }
          out[((size_t(b) * Ho + oy) * Wo + ox) * C + c] = epilogue(s, epi);
        }
  return out;
}

std::vector<double> conv_transpose2x2_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W,
                                           uint32_t Cin, const std::vector<float>& w, uint32_t Cout,
                                           const std::vector<float>* bias, uint32_t epi) {
  std::vector<double> out(size_t(B) * 2 * H * 2 * W * Cout);
  for (uint32_t b = 0; b < B; ++b)
    for (uint32_t y = 0; y < H; ++y)
      for (uint32_t xx = 0; xx < W; ++xx)
        for (uint32_t dy = 0; dy < 2; ++dy)
          for (uint32_t dx = 0; dx < 2; ++dx)
            for (uint32_t co = 0; co < Cout; ++co) {
              double s = bias ? (*bias)[co] : 0.0;
              for (uint32_t ci = 0; ci < Cin; ++ci)
                s += double(x[((size_t(b) * H + y) * W + xx) * Cin + ci]) *
                     w[((size_t(ci) * Cout + co) * 2 + dy) * 2 + dx];
              out[((size_t(b) * 2 * H + 2 * y + dy) * 2 * W + 2 * xx + dx) * Cout + co] = epilogue(s, epi);
            }
  return out;
}

}  // namespace esam::ref
