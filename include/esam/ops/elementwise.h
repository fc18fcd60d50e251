#pragma once
// Elementwise f32 kernels. `out` may be the same tensor as an input (in place); other partial overlaps
// are not supported. Shapes are checked exactly; empty tensors are a no-op.
#include "esam/gpu/recorder.h"

namespace esam::ops {

enum class Unary : uint32_t { relu, gelu, sigmoid, exp };  // gelu: exact erf form
enum class Binary : uint32_t { add, mul };

// out = op(x); x and out have the same shape.
void unary(gpu::Recorder& rec, Unary op, const gpu::Tensor& x, const gpu::Tensor& out);

// out = a op b; a, b and out have the same shape (no broadcasting).
void binary(gpu::Recorder& rec, Binary op, const gpu::Tensor& a, const gpu::Tensor& b, const gpu::Tensor& out);

// Per-channel affine over the last dim: out[r, c] = x[r, c] * scale[c] + shift[c]. x and out have the
// same shape [..., C]; scale and shift have C elements; a null scale means 1, a null shift means 0.
void channel_affine(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor* scale, const gpu::Tensor* shift,
                    const gpu::Tensor& out);

}  // namespace esam::ops
