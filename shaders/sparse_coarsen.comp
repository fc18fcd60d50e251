#version 450
// Parent coordinates for a stride-2 down-sampling: q = floor(c / 2s) * 2s per axis. 2s is a power of
// two, so in two's complement this is c & ~(2s - 1), a true floor for negative c as well.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;  // RGBA32I [n]
layout(std430, binding = 1) writeonly buffer Out { ivec4 parents[]; };

layout(push_constant) uniform Push {
  uint n;
  int keep;  // ~(2s - 1)
} p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.n) return;
  parents[i] = ivec4(texelFetch(Coords, int(i)).xyz & p.keep, 0);
}
