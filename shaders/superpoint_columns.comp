#version 450
// Superpoint-level mask logits to points, for a last mask level of mode "SP" (OneFormer3D-style masks):
//   out[q, j] = in[q, sp[j]]  for in f32 [Q, M], sp i32 [N] with ids in [0, M) (checked on the host when the
// ids are uploaded), out f32 [Q, N]. One element per invocation; the row index comes from a fast division.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer In;
layout(binding = 1) uniform isamplerBuffer Sp;
layout(std430, binding = 2) writeonly buffer Out { float o[]; };

layout(push_constant) uniform Push {
  uint total;               // Q * N
  uint N, n_magic, n_shift;  // point count and its fast_div
  uint M;
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint q = esam_fast_div(e, p.n_magic, p.n_shift), j = e - q * p.N;
  o[e] = texelFetch(In, int(q * p.M + uint(texelFetch(Sp, int(j)).x))).x;
}
