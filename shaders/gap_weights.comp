#version 450
// Geometric-aware pooling (docs/inference.md §4): w_j = 2·sigmoid(v · h_j) (v = the bias-free Lin(C→1)) and the
// weighted point features w_j · F_P[j] whose segment mean becomes the superpoint feature. One invocation
// per point: the C-long dot product is done here instead of a GEMM with a single output column.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"
#include "common.glsl"

layout(binding = 0) uniform samplerBuffer H;      // [N, Ch] hidden features
layout(binding = 1) uniform samplerBuffer V;      // [Ch] weight of the score layer
layout(binding = 2) uniform samplerBuffer Feats;  // [N, C]
layout(std430, binding = 3) writeonly buffer W { float w[]; };          // [N]
layout(std430, binding = 4) writeonly buffer Weighted { float wf[]; };  // [N, C]

layout(push_constant) uniform Push { uint N, C, Ch; } p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.N) return;
  float logit = 0.0;
  for (uint c = 0u; c < p.Ch; ++c) logit = fma(texelFetch(V, int(c)).x, texelFetch(H, int(j * p.Ch + c)).x, logit);
  const float wj = 2.0 * esam_sigmoid(logit);
  w[j] = wj;
  const uint base = j * p.C;
  for (uint c = 0u; c < p.C; ++c) wf[base + c] = wj * texelFetch(Feats, int(base + c)).x;
}
