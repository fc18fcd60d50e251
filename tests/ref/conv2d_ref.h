#pragma once
// Naive CPU references of the channels-last convolutions (double accumulation); epi: 0 none, 1 relu, 2 gelu.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

// x [B, H, W, Cin], w [Cout, Cin, kh, kw] -> [B, Ho, Wo, Cout].
std::vector<double> conv2d_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t Cin,
                                const std::vector<float>& w, uint32_t Cout, uint32_t kh, uint32_t kw,
                                const std::vector<float>* bias, uint32_t stride, uint32_t pad, uint32_t epi);

// x [B, H, W, C], w [C, 1, kh, kw] -> [B, Ho, Wo, C].
std::vector<double> depthwise_conv2d_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                          const std::vector<float>& w, uint32_t kh, uint32_t kw,
                                          const std::vector<float>* bias, uint32_t stride, uint32_t pad, uint32_t epi);

// x [B, H, W, Cin], w [Cin, Cout, 2, 2] -> [B, 2H, 2W, Cout].
std::vector<double> conv_transpose2x2_nhwc(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W,
                                           uint32_t Cin, const std::vector<float>& w, uint32_t Cout,
                                           const std::vector<float>* bias, uint32_t epi);

}  // namespace esam::ref
