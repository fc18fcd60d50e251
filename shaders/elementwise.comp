#version 450
// Elementwise f32 kernels, 4 contiguous elements per invocation (flat index, 2-D grid):
//   binary  add / mul            out = a op b            (same shapes)
//   affine  per channel          out = x*scale[c] + shift[c] over [rows, C], c = element % C
//   unary   relu / gelu / sigmoid / exp
// Inputs are texel buffers: RGBA32F when VEC4 (n, and C for affine, multiples of 4), else R32F.
// The output may alias an input: each invocation reads its own elements before it writes them.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "common.glsl"
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const uint OP = 0;
layout(constant_id = 2) const bool VEC4 = false;
layout(constant_id = 3) const bool HAS_SCALE = false;
layout(constant_id = 4) const bool HAS_SHIFT = false;

layout(binding = 0) uniform samplerBuffer A;      // a or x
layout(binding = 1) uniform samplerBuffer B;      // b, or scale [C] for affine
layout(binding = 2) uniform samplerBuffer Shift;  // shift [C] for affine
layout(std430, binding = 3) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint n;                      // elements
  uint C, c_magic, c_shift;    // channels and their fast_div (affine only)
} p;

// Must match ops::detail::EwOp in src/ops/elementwise.cpp.
const uint OP_ADD = 0u, OP_MUL = 1u, OP_AFFINE = 2u, OP_RELU = 3u, OP_GELU = 4u, OP_SIGMOID = 5u, OP_EXP = 6u;

float apply(float a, float b, float s) {
  if (OP == OP_ADD) return a + b;
  if (OP == OP_MUL) return a * b;
  if (OP == OP_AFFINE) return fma(a, b, s);
  if (OP == OP_RELU) return max(a, 0.0);
  if (OP == OP_GELU) return esam_gelu(a);
  if (OP == OP_SIGMOID) return esam_sigmoid(a);
  return exp(a);
}

void main() {
  const uint e0 = esam_flat_invocation() * 4u;
  if (e0 >= p.n) return;
  vec4 a, b = vec4(1.0), s = vec4(0.0);
  if (VEC4) {
    a = texelFetch(A, int(e0 >> 2));
    if (OP == OP_ADD || OP == OP_MUL) b = texelFetch(B, int(e0 >> 2));
    if (OP == OP_AFFINE) {
      const int c4 = int((e0 - esam_fast_div(e0, p.c_magic, p.c_shift) * p.C) >> 2);
      if (HAS_SCALE) b = texelFetch(B, c4);
      if (HAS_SHIFT) s = texelFetch(Shift, c4);
    }
  } else {
    // Clamp the tail to the last element instead of branching; those lanes are not stored.
    const uint last = p.n - 1u;
    uint c = OP == OP_AFFINE ? e0 - esam_fast_div(e0, p.c_magic, p.c_shift) * p.C : 0u;  // then wrap by hand
    for (uint j = 0u; j < 4u; ++j) {
      const int e = int(min(e0 + j, last));
      a[j] = texelFetch(A, e).x;
      if (OP == OP_ADD || OP == OP_MUL) b[j] = texelFetch(B, e).x;
      if (OP == OP_AFFINE) {
        if (HAS_SCALE) b[j] = texelFetch(B, int(c)).x;
        if (HAS_SHIFT) s[j] = texelFetch(Shift, int(c)).x;
        if (++c == p.C) c = 0u;
      }
    }
  }
  vec4 r;
  for (uint j = 0u; j < 4u; ++j) r[j] = apply(a[j], b[j], s[j]);
  if (VEC4) {
    o[e0 >> 2] = r;
  } else {
    for (uint j = 0u; j < 4u; ++j) {
      const uint e = e0 + j;
      if (e < p.n) o[e >> 2][e & 3u] = r[j];
    }
  }
}
