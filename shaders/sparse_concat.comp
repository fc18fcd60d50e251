#version 450
// Channel concatenation on one coordinate set: out[v] = [a[v, 0..Ca), b[v, 0..Cb)], one element per
// invocation. See src/sparse/sparse_ops.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer A;  // R32F [V * Ca]
layout(binding = 1) uniform samplerBuffer B;  // R32F [V * Cb]
layout(std430, binding = 2) writeonly buffer Out { float o[]; };

layout(push_constant) uniform Push {
  uint total;  // V * (Ca + Cb)
  uint C, c_magic, c_shift;  // Ca + Cb and its fast_div
  uint Ca, Cb;
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint v = esam_fast_div(e, p.c_magic, p.c_shift), c = e - v * p.C;
  o[e] = c < p.Ca ? texelFetch(A, int(v * p.Ca + c)).x : texelFetch(B, int(v * p.Cb + c - p.Ca)).x;
}
