#version 450
// Upsweep of the reduce-then-scan exclusive scan: the sum of each block of local_size·4·VECS elements
// (invocation i of a workgroup owns 4·VECS contiguous elements). See src/ops/scan.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"
#include "scan_load.glsl"
#include "wg_scan.glsl"

layout(constant_id = 1) const uint VECS = 4;           // RGBA32UI fetches per invocation
layout(constant_id = 2) const bool PREDICATE = false;  // count nonzero elements instead of summing

layout(binding = 0) uniform usamplerBuffer src;  // RGBA32UI view over n elements
layout(std430, binding = 1) writeonly buffer Sums { uint sums[]; };

layout(push_constant) uniform Push {
  uint n;
  uint blocks;
} p;

void main() {
  const uint block = esam_flat_group();
  if (block >= p.blocks) return;  // whole workgroups only, so no barrier is skipped by part of one
  const uint first = (block * gl_WorkGroupSize.x + gl_LocalInvocationID.x) * (4u * VECS);
  uint s = 0u;
  for (uint j = 0u; j < VECS; ++j) {
    const uvec4 x = esam_load_u32x4(src, first + 4u * j, p.n, PREDICATE);
    s += x.x + x.y + x.z + x.w;
  }
  const uint before = wg_exclusive_sum(s);
  if (gl_LocalInvocationID.x == gl_WorkGroupSize.x - 1u) sums[block] = before + s;
}
