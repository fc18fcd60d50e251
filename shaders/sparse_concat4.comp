#version 450
// sparse_concat.comp for channel counts that are whole RGBA texels (Ca, Cb multiples of 4, the network's
// case): one vec4 per invocation, a quarter of the invocations and of the scalar SSBO stores.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer A;  // RGBA32F [V * Ca / 4]
layout(binding = 1) uniform samplerBuffer B;  // RGBA32F [V * Cb / 4]
layout(std430, binding = 2) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint total;  // V * (Ca + Cb) / 4
  uint C, c_magic, c_shift;  // (Ca + Cb) / 4 and its fast_div
  uint Ca, Cb;               // in texels
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint v = esam_fast_div(e, p.c_magic, p.c_shift), c = e - v * p.C;
  o[e] = c < p.Ca ? texelFetch(A, int(v * p.Ca + c)) : texelFetch(B, int(v * p.Cb + c - p.Ca));
}
