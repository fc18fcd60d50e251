#version 450
// Geometric-aware pooling (docs/inference.md §4): q_j = (p_j − c_s) / (d_s + 0.01) with s = superpoint of j,
// c_s the mean xyz of s and d_s = max over the axes of (max − min) of s — one scalar per superpoint.
// The minimum arrives as the segment max of −xyz, so max − min is computed as max + (−min), which is
// the same fp32 operation. One invocation per point.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Xyz;      // [N, 3]
layout(binding = 1) uniform isamplerBuffer Ids;     // [N]
layout(binding = 2) uniform samplerBuffer Mean;     // [M, 3]
layout(binding = 3) uniform samplerBuffer Max;      // [M, 3]
layout(binding = 4) uniform samplerBuffer NegMin;   // [M, 3]
layout(std430, binding = 5) writeonly buffer Out { float q[]; };  // [N, 3]

layout(push_constant) uniform Push { uint N; } p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.N) return;
  const int s = texelFetch(Ids, int(j)).x;
  float d = 0.0;
  for (int a = 0; a < 3; ++a) d = max(d, texelFetch(Max, 3 * s + a).x + texelFetch(NegMin, 3 * s + a).x);
  const float denom = d + 0.01;
  for (int a = 0; a < 3; ++a)
    q[3u * j + uint(a)] = (texelFetch(Xyz, int(3u * j) + a).x - texelFetch(Mean, 3 * s + a).x) / denom;
}
