// Channels-last convolutions vs the naive reference: dense (im2col + GEMM, the 1×1 GEMM shortcut, K not a
// multiple of 4, chunked im2col), depthwise (both texel paths, strides, padding, epilogues) and the 2×2
// stride-2 transposed convolution; bias null/non-null; argument errors.
#include "esam/ops/conv2d.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/conv2d_ref.h"

using namespace esam;
using gpu::DType;
using ops::Epilogue;

namespace {

uint32_t out_size(uint32_t in, uint32_t k, uint32_t pad, uint32_t stride) { return (in + 2 * pad - k) / stride + 1; }

void run_conv(uint32_t B, uint32_t H, uint32_t W, uint32_t Cin, uint32_t Cout, uint32_t kh, uint32_t kw,
              uint32_t stride, uint32_t pad, Epilogue epi, bool with_bias, uint32_t seed) {
  auto x = test::random_floats(size_t(B) * H * W * Cin, seed);
  auto w = test::random_floats(size_t(Cout) * Cin * kh * kw, seed + 1);
  auto bias = test::random_floats(Cout, seed + 2);
  auto X = test::upload(DType::f32, {B, H, W, Cin}, x);
  auto Wt = test::upload(DType::f32, {Cout, Cin, kh, kw}, w);
  auto Bias = test::upload(DType::f32, {Cout}, bias);
  const uint32_t Ho = out_size(H, kh, pad, stride), Wo = out_size(W, kw, pad, stride);
  auto Y = test::arena().tensor(DType::f32, {B, Ho, Wo, Cout});
  gpu::Recorder rec(test::ctx());
  ops::conv2d_nhwc(rec, X, Wt, with_bias ? &Bias : nullptr, Y, {stride, pad, epi});
  rec.run();
  auto want =
      ref::conv2d_nhwc(x, B, H, W, Cin, w, Cout, kh, kw, with_bias ? &bias : nullptr, stride, pad, uint32_t(epi));
  test::expect_close(test::download<float>(Y), want, 1e-6,
                     "B=" + std::to_string(B) + " " + std::to_string(H) + "x" + std::to_string(W) +
                         " Cin=" + std::to_string(Cin) + " Cout=" + std::to_string(Cout) + " k=" + std::to_string(kh) +
                         "x" + std::to_string(kw) + " s=" + std::to_string(stride) + " p=" + std::to_string(pad));
}

void run_depthwise(uint32_t B, uint32_t H, uint32_t W, uint32_t C, uint32_t k, uint32_t stride, uint32_t pad,
                   Epilogue epi, bool with_bias, uint32_t seed) {
  auto x = test::random_floats(size_t(B) * H * W * C, seed);
  auto w = test::random_floats(size_t(C) * k * k, seed + 1);
  auto bias = test::random_floats(C, seed + 2);
  auto X = test::upload(DType::f32, {B, H, W, C}, x);
  auto Wt = test::upload(DType::f32, {C, 1, k, k}, w);
  auto Bias = test::upload(DType::f32, {C}, bias);
  const uint32_t Ho = out_size(H, k, pad, stride), Wo = out_size(W, k, pad, stride);
  auto Y = test::arena().tensor(DType::f32, {B, Ho, Wo, C});
  gpu::Recorder rec(test::ctx());
  ops::depthwise_conv2d_nhwc(rec, X, Wt, with_bias ? &Bias : nullptr, Y, {stride, pad, epi});
  rec.run();
  auto want =
      ref::depthwise_conv2d_nhwc(x, B, H, W, C, w, k, k, with_bias ? &bias : nullptr, stride, pad, uint32_t(epi));
  test::expect_close(test::download<float>(Y), want, 1e-6,
                     "B=" + std::to_string(B) + " " + std::to_string(H) + "x" + std::to_string(W) +
                         " C=" + std::to_string(C) + " k=" + std::to_string(k) + " s=" + std::to_string(stride) +
                         " p=" + std::to_string(pad));
}

void run_transpose(uint32_t B, uint32_t H, uint32_t W, uint32_t Cin, uint32_t Cout, Epilogue epi, bool with_bias,
                   uint32_t seed) {
  auto x = test::random_floats(size_t(B) * H * W * Cin, seed);
  auto w = test::random_floats(size_t(Cin) * Cout * 4, seed + 1);
  auto bias = test::random_floats(Cout, seed + 2);
  auto X = test::upload(DType::f32, {B, H, W, Cin}, x);
  auto Wt = test::upload(DType::f32, {Cin, Cout, 2, 2}, w);
  auto Bias = test::upload(DType::f32, {Cout}, bias);
  auto Y = test::arena().tensor(DType::f32, {B, 2 * H, 2 * W, Cout});
  gpu::Recorder rec(test::ctx());
  ops::conv_transpose2x2_nhwc(rec, X, Wt, with_bias ? &Bias : nullptr, Y, epi);
  rec.run();
  auto want = ref::conv_transpose2x2_nhwc(x, B, H, W, Cin, w, Cout, with_bias ? &bias : nullptr, uint32_t(epi));
  test::expect_close(test::download<float>(Y), want, 1e-6,
                     "B=" + std::to_string(B) + " " + std::to_string(H) + "x" + std::to_string(W) +
                         " Cin=" + std::to_string(Cin) + " Cout=" + std::to_string(Cout));
}

}  // namespace

TEST(KernelConv2d, PatchEmbeddingShapes) {
  // TinyViT's stem at a small size: 3→8 3×3 s2 p1 (K = 27, padded to 28) with GELU, then 8→16 3×3 s2 p1.
  run_conv(1, 32, 32, 3, 8, 3, 3, 2, 1, Epilogue::gelu, true, 1);
  run_conv(1, 16, 16, 8, 16, 3, 3, 2, 1, Epilogue::none, true, 2);
  run_conv(1, 17, 15, 3, 5, 3, 3, 2, 1, Epilogue::gelu, true, 3);  // odd sizes
}

TEST(KernelConv2d, OddShapesStridesPadding) {
  uint32_t seed = 10;
  run_conv(2, 7, 9, 5, 7, 3, 3, 1, 1, Epilogue::none, true, seed += 3);  // Cin % 4 != 0: scalar im2col
  run_conv(2, 9, 7, 12, 13, 3, 3, 1, 1, Epilogue::relu, false, seed += 3);
  run_conv(1, 11, 10, 4, 6, 5, 3, 2, 2, Epilogue::gelu, true, seed += 3);  // non-square kernel
  run_conv(1, 8, 8, 8, 4, 3, 3, 3, 0, Epilogue::none, true, seed += 3);    // stride 3, no padding
  run_conv(1, 5, 6, 3, 3, 2, 2, 2, 0, Epilogue::none, false, seed += 3);
  run_conv(1, 4, 4, 4, 4, 1, 1, 2, 1, Epilogue::none, true, seed += 3);  // 1×1 with stride and padding
  run_conv(1, 3, 3, 4, 5, 3, 3, 1, 2, Epilogue::none, true, seed += 3);  // padding larger than needed
}

TEST(KernelConv2d, PointwiseIsAGemm) {
  run_conv(2, 9, 11, 16, 24, 1, 1, 1, 0, Epilogue::gelu, true, 30);
  run_conv(1, 5, 7, 7, 9, 1, 1, 1, 0, Epilogue::none, false, 31);  // Cin % 4 != 0: the GEMM's scalar path
  run_conv(1, 13, 13, 64, 32, 1, 1, 1, 0, Epilogue::relu, true, 32);
}

TEST(KernelConv2d, NeckShapeInChunks) {
  // 3×3 s1 p1 with K = 9·64 = 576: 2304 bytes per im2col row; 2 × 96 × 80 = 15360
  // rows take two chunks (14336 rows each at most).
  run_conv(2, 96, 80, 64, 8, 3, 3, 1, 1, Epilogue::none, true, 40);
}

TEST(KernelConv2d, EmptyIsANoOp) {
  run_conv(0, 5, 5, 4, 4, 3, 3, 1, 1, Epilogue::none, true, 50);
  run_conv(1, 5, 5, 4, 0, 3, 3, 1, 1, Epilogue::none, true, 51);
  run_conv(1, 5, 5, 0, 3, 3, 3, 1, 1, Epilogue::relu, true, 52);  // no input channels: epi(bias)
}

TEST(KernelConv2d, ArgumentErrorsAreClear) {
  auto X = test::arena().tensor(DType::f32, {1, 8, 8, 4});
  auto Wt = test::arena().tensor(DType::f32, {6, 4, 3, 3});
  auto Wbad = test::arena().tensor(DType::f32, {6, 5, 3, 3});
  auto Y = test::arena().tensor(DType::f32, {1, 8, 8, 6});
  auto Ybad = test::arena().tensor(DType::f32, {1, 4, 4, 6});
  auto Bias = test::arena().tensor(DType::f32, {5});
  auto X3 = test::arena().tensor(DType::f32, {8, 8, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error(
      [&] {
        ops::conv2d_nhwc(rec, X, Wbad, nullptr, Y, {1, 1});
      },
      "weight must be [Cout, Cin = 4, kh, kw]");
  test::expect_error([&] { ops::conv2d_nhwc(rec, X, Wt, nullptr, Ybad, {1, 1}); }, "out must be f32[1, 8, 8, 6]");
  test::expect_error([&] { ops::conv2d_nhwc(rec, X, Wt, &Bias, Y, {1, 1}); }, "bias must be f32 [6]");
  test::expect_error([&] { ops::conv2d_nhwc(rec, X3, Wt, nullptr, Y, {1, 1}); }, "x must be [B, H, W, C]");
  test::expect_error([&] { ops::conv2d_nhwc(rec, X, Wt, nullptr, Y, {0, 1}); }, "stride must be >= 1");
  auto Xs = test::arena().tensor(DType::f32, {1, 8, 8, 6});
  test::expect_error([&] { ops::conv2d_nhwc(rec, Xs, Wt, nullptr, Xs, {1, 1}); }, "Cin = 6");
}

TEST(KernelDepthwise, MbconvAndMergingShapes) {
  // 3×3 pad 1, stride 1 and 2, GELU; C multiple of 4 (texels) and not.
  uint32_t seed = 100;
  for (uint32_t C : {16u, 20u, 7u, 1u, 6u})
    for (uint32_t s : {1u, 2u}) run_depthwise(2, 13, 11, C, 3, s, 1, Epilogue::gelu, true, seed += 3);
}

TEST(KernelDepthwise, OddSizesEpiloguesKernels) {
  uint32_t seed = 200;
  run_depthwise(1, 1, 1, 8, 3, 1, 1, Epilogue::none, true, seed += 3);
  run_depthwise(1, 9, 23, 12, 3, 1, 1, Epilogue::relu, false, seed += 3);  // Wo not a multiple of 8
  run_depthwise(1, 17, 17, 4, 5, 2, 2, Epilogue::none, true, seed += 3);
  run_depthwise(1, 8, 9, 5, 1, 1, 0, Epilogue::gelu, false, seed += 3);
  run_depthwise(3, 6, 5, 8, 3, 1, 0, Epilogue::none, true, seed += 3);  // no padding
  run_depthwise(1, 15, 14, 8, 7, 3, 3, Epilogue::gelu, true, seed += 3);
  run_depthwise(1, 64, 64, 32, 3, 1, 1, Epilogue::gelu, true, seed += 3);  // TinyViT's local conv, 32 channels
}

TEST(KernelDepthwise, EmptyIsANoOp) {
  run_depthwise(0, 5, 5, 4, 3, 1, 1, Epilogue::none, true, 300);
  run_depthwise(1, 5, 5, 0, 3, 1, 1, Epilogue::none, true, 301);
}

TEST(KernelDepthwise, ArgumentErrorsAreClear) {
  auto X = test::arena().tensor(DType::f32, {1, 8, 8, 4});
  auto Wt = test::arena().tensor(DType::f32, {4, 1, 3, 3});
  auto Wbad = test::arena().tensor(DType::f32, {4, 2, 3, 3});
  auto Wbig = test::arena().tensor(DType::f32, {4, 1, 9, 9});
  auto Y = test::arena().tensor(DType::f32, {1, 8, 8, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error(
      [&] {
        ops::depthwise_conv2d_nhwc(rec, X, Wbad, nullptr, Y, {1, 1});
      },
      "weight must be [C = 4, 1, kh, kw]");
  test::expect_error(
      [&] {
        ops::depthwise_conv2d_nhwc(rec, X, Wbig, nullptr, Y, {1, 4});
      },
      "kernel sizes must be in [1, 7]");
  test::expect_error(
      [&] {
        ops::depthwise_conv2d_nhwc(rec, X, Wt, nullptr, Y, {2, 1});
      },
      "out must be f32[1, 4, 4, 4]");
  test::expect_error([&] { ops::depthwise_conv2d_nhwc(rec, X, Wt, nullptr, X, {1, 1}); }, "out must not overlap x");
}

TEST(KernelConvTranspose, DecoderUpscalingShapes) {
  run_transpose(3, 8, 8, 32, 8, Epilogue::gelu, true, 400);  // (a small 256→64 at 64²)
  run_transpose(2, 16, 16, 8, 4, Epilogue::gelu, true, 401);
  run_transpose(1, 5, 7, 12, 3, Epilogue::none, false, 402);  // odd sizes, Cout % 4 != 0
  run_transpose(2, 3, 4, 5, 6, Epilogue::relu, true, 403);    // Cin % 4 != 0: the GEMM's scalar path
  run_transpose(1, 1, 1, 4, 1, Epilogue::none, true, 404);
}

TEST(KernelConvTranspose, EmptyAndErrors) {
  run_transpose(0, 4, 4, 4, 4, Epilogue::none, true, 410);
  auto X = test::arena().tensor(DType::f32, {1, 4, 4, 8});
  auto Wt = test::arena().tensor(DType::f32, {8, 3, 2, 2});
  auto Wbad = test::arena().tensor(DType::f32, {8, 3, 3, 3});
  auto Y = test::arena().tensor(DType::f32, {1, 8, 8, 3});
  auto Ybad = test::arena().tensor(DType::f32, {1, 8, 7, 3});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::conv_transpose2x2_nhwc(rec, X, Wbad, nullptr, Y); },
                     "weight must be [Cin = 8, Cout, 2, 2]");
  test::expect_error([&] { ops::conv_transpose2x2_nhwc(rec, X, Wt, nullptr, Ybad); }, "out must be f32[1, 8, 8, 3]");
}
