#version 450
// Last step of unique(): representative rows (rep[i] == i) are ranked by the exclusive scan of their
// flags, so voxel v is the v-th distinct coordinate in order of first occurrence. Writes the unique
// coordinates and inverse[i] = index of row i's coordinate. See src/sparse/sparse_hash.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;  // RGBA32I [n]
layout(binding = 1) uniform isamplerBuffer Rep;     // R32I [n]
layout(binding = 2) uniform usamplerBuffer Rank;    // R32UI [n]
layout(std430, binding = 3) writeonly buffer OutCoords { ivec4 out_coords[]; };
layout(std430, binding = 4) writeonly buffer Inverse { int inverse[]; };

layout(push_constant) uniform Push {
  uint n;
} p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.n) return;
  const int r = texelFetch(Rep, int(i)).x;
  inverse[i] = int(texelFetch(Rank, r).x);
  if (r == int(i)) out_coords[texelFetch(Rank, r).x] = ivec4(texelFetch(Coords, r).xyz, 0);
}
