#pragma once
// Dense GEMM with a fused epilogue: C = epilogue(A · Bᵀ + bias).
#include "esam/gpu/recorder.h"

namespace esam::ops {

enum class Epilogue : uint32_t { none = 0, relu = 1, gelu = 2 };

// Strided/batched form. All sizes and offsets in elements; batch b uses A + b·sa, B + b·sb, C + b·sc.
struct GemmArgs {
  uint32_t M = 0, N = 0, K = 0;
  uint32_t lda = 0, ldb = 0, ldc = 0;  // 0 = dense (K, K, N)
  uint32_t a_off = 0, b_off = 0, c_off = 0, bias_off = 0;
  uint32_t batch = 1;
  uint32_t sa = 0, sb = 0, sc = 0;
  Epilogue epilogue = Epilogue::none;
  // N changes from call to call (e.g. a frame's superpoints): the column block is then one fixed choice, so
  // that a new N never builds a new pipeline mid-stream (the sums do not depend on the block).
  bool varying_n = false;
};

// A: [M, K], B: [N, K] (nn.Linear weight), bias: [N] or null, C: [M, N]; f32.
void gemm(gpu::Recorder& rec, const gpu::Tensor& A, const gpu::Tensor& B, const gpu::Tensor* bias, const gpu::Tensor& C,
          Epilogue epilogue = Epilogue::none, bool varying_n = false);

void gemm_strided(gpu::Recorder& rec, const gpu::Tensor& A, const gpu::Tensor& B, const gpu::Tensor* bias,
                  const gpu::Tensor& C, GemmArgs args);

}  // namespace esam::ops
