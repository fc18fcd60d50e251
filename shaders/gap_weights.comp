#version 450
// Geometric-aware pooling, steps 6–7 (spec §4): w_j = 2·sigmoid(logit_j) and the weighted point features
// w_j · F_P[j] whose segment mean becomes the superpoint feature. One invocation per point.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"
#include "common.glsl"

layout(binding = 0) uniform samplerBuffer Logit;  // [N]
layout(binding = 1) uniform samplerBuffer Feats;  // [N, C]
layout(std430, binding = 2) writeonly buffer W { float w[]; };          // [N]
layout(std430, binding = 3) writeonly buffer Weighted { float wf[]; };  // [N, C]

layout(push_constant) uniform Push { uint N, C; } p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.N) return;
  const float wj = 2.0 * esam_sigmoid(texelFetch(Logit, int(j)).x);
  w[j] = wj;
  const uint base = j * p.C;
  for (uint c = 0u; c < p.C; ++c) wf[base + c] = wj * texelFetch(Feats, int(base + c)).x;
}
