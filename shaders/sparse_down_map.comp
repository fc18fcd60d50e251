#version 450
// Stride-2, K = 2 down-sampling map, scattered from the input side: input j with coordinate c has parent
// o = parent[j] at q = c & keep and kernel index k = i_x + 2 i_y + 4 i_z with i = (c - q) / s, so
// neighbors[o * 8 + k] = j (unique: distinct inputs give distinct (o, k)). neighbors is pre-filled
// with -1. See src/sparse/sparse_kernel_map.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;  // RGBA32I [n], fine coordinates (multiples of s)
layout(binding = 1) uniform isamplerBuffer Parent;  // R32I [n]
layout(std430, binding = 2) writeonly buffer Neighbors { int neighbors[]; };

layout(push_constant) uniform Push {
  uint n;
  int keep;    // ~(2s - 1)
  int log2s;
} p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.n) return;
  const ivec3 c = texelFetch(Coords, int(j)).xyz;
  const ivec3 i = ((c - (c & p.keep)) >> p.log2s) & 1;
  const int k = i.x + 2 * i.y + 4 * i.z;
  neighbors[texelFetch(Parent, int(j)).x * 8 + k] = int(j);
}
