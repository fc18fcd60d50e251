#version 450
// The point-mask MLP's input (docs/inference.md §5.1, x_pts_mask): row j = [x, y, z, 0, F_P[j]] — the raw coordinates,
// one zero of padding so that the row (C + 4 floats) stays a whole number of RGBA texels for the GEMM
// (the matching weight column is zero as well), then the point features. One invocation per point.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Xyz;    // R32F [N, 3]
layout(binding = 1) uniform samplerBuffer Feats;  // RGBA32F [N, C], C % 4 == 0
layout(std430, binding = 2) writeonly buffer Out { vec4 o[]; };  // [N, C + 4]

layout(push_constant) uniform Push { uint N, C4; } p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.N) return;
  const int x = int(3u * j);
  const uint base = j * (p.C4 + 1u);
  o[base] = vec4(texelFetch(Xyz, x).x, texelFetch(Xyz, x + 1).x, texelFetch(Xyz, x + 2).x, 0.0);
  for (uint c = 0u; c < p.C4; ++c) o[base + 1u + c] = texelFetch(Feats, int(j * p.C4 + c));
}
