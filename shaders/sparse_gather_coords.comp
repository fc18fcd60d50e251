#version 450
// out[r] = coords[idx[r]] for r < count[0] (the compacted selection). See src/sparse/sparse_ops.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;  // RGBA32I [n]
layout(binding = 1) uniform usamplerBuffer Idx;     // R32UI [n]
layout(binding = 2) uniform usamplerBuffer Count;   // R32UI [1]
layout(std430, binding = 3) writeonly buffer Out { ivec4 out_coords[]; };

layout(push_constant) uniform Push {
  uint n;
} p;

void main() {
  const uint r = esam_flat_invocation();
  if (r >= p.n || r >= texelFetch(Count, 0).x) return;
  out_coords[r] = texelFetch(Coords, int(texelFetch(Idx, int(r)).x));
}
