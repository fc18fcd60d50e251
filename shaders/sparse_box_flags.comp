#version 450
// flags[i] = coords[i] lies in the inclusive box [lo, hi] (all three axes). See src/sparse/sparse_ops.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;  // RGBA32I [n]
layout(std430, binding = 1) writeonly buffer Flags { uint flags[]; };

layout(push_constant) uniform Push {
  uint n;
  int lo_x, lo_y, lo_z, hi_x, hi_y, hi_z;
} p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.n) return;
  const ivec3 c = texelFetch(Coords, int(i)).xyz;
  const bool inside = all(greaterThanEqual(c, ivec3(p.lo_x, p.lo_y, p.lo_z))) &&
                      all(lessThanEqual(c, ivec3(p.hi_x, p.hi_y, p.hi_z)));
  flags[i] = inside ? 1u : 0u;
}
