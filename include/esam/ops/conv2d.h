#pragma once
// Dense and depthwise 2D convolutions and the 2×2 stride-2 transposed convolution over channels-last
// feature maps [B, H, W, C] (f32), with PyTorch's weight layouts and zero padding.
#include "esam/gpu/recorder.h"
#include "esam/ops/gemm.h"

namespace esam::ops {

struct Conv2dArgs {
  uint32_t stride = 1;
  uint32_t pad = 0;                    // zero padding on every side
  Epilogue epilogue = Epilogue::none;  // applied after the bias
};

// out[b, oy, ox, co] = epi(bias[co] + Σ_{ci,ky,kx} x[b, oy·s + ky − pad, ox·s + kx − pad, ci] · w[co, ci, ky, kx]).
// x [B, H, W, Cin], weight [Cout, Cin, kh, kw], bias [Cout] or null, out [B, Ho, Wo, Cout] with
// Ho = (H + 2·pad − kh) / stride + 1 (likewise Wo). Shapes are checked exactly; out must not overlap x.
// 1×1 stride-1 unpadded convolutions are one GEMM over the pixels; the others go through an im2col in row
// chunks of at most 32 MiB of rec.scratch (one chunk buffer per call, plus a repacked weight copy).
void conv2d_nhwc(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor& weight, const gpu::Tensor* bias,
                 const gpu::Tensor& out, Conv2dArgs args = {});

// Depthwise (groups = C): out[b, oy, ox, c] = epi(bias[c] + Σ_{ky,kx} x[b, oy·s + ky − pad, ox·s + kx − pad, c] · w[c,
// 0, ky, kx]). x [B, H, W, C], weight [C, 1, kh, kw], bias [C] or null, out [B, Ho, Wo, C]; out must not overlap x. kh,
// kw in [1, 7] and stride in [1, 4] (the kernel loops are unrolled per size).
void depthwise_conv2d_nhwc(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor& weight, const gpu::Tensor* bias,
                           const gpu::Tensor& out, Conv2dArgs args = {});

// ConvTranspose2d with kernel 2, stride 2, no padding:
// out[b, 2y + dy, 2x + dx, co] = epi(bias[co] + Σ_ci x[b, y, x, ci] · w[ci, co, dy, dx]).
// x [B, H, W, Cin], weight [Cin, Cout, 2, 2], bias [Cout] or null, out [B, 2H, 2W, Cout]; out must not
// overlap x. The weight is repacked into rec.scratch (16·Cin·Cout bytes) on every call, then two GEMMs.
void conv_transpose2x2_nhwc(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor& weight,
                            const gpu::Tensor* bias, const gpu::Tensor& out, Epilogue epilogue = Epilogue::none);

}  // namespace esam::ops
