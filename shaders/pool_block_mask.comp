#version 450
// Point mask → superpoint attention mask, second half (docs/inference.md §5.4): blocked[q, s] = score[q, s] > 0.5,
// except that every entry equal to its row's minimum is unblocked (no row is ever fully blocked).
// One invocation per row.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Score;  // [Q, M]
layout(std430, binding = 1) writeonly buffer Out { uint blocked[]; };  // [Q, M]

layout(push_constant) uniform Push { uint Q, M; } p;

void main() {
  const uint q = esam_flat_invocation();
  if (q >= p.Q) return;
  const uint base = q * p.M;
  float lo = texelFetch(Score, int(base)).x;
  for (uint s = 1u; s < p.M; ++s) lo = min(lo, texelFetch(Score, int(base + s)).x);
  for (uint s = 0u; s < p.M; ++s) {
    const float v = texelFetch(Score, int(base + s)).x;
    blocked[base + s] = (v > 0.5 && v != lo) ? 1u : 0u;
  }
}
