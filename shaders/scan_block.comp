#version 450
// Downsweep of the reduce-then-scan exclusive scan: each workgroup scans its block of local_size·4·VECS
// elements (invocation i owns 4·VECS contiguous ones) and adds the block's offset (the scanned block
// sums of the upsweep). With one block it is the whole scan and can also write the total.
// COMPACT turns it into stream compaction: out[prefix] = i for every kept (nonzero) element i, which
// keeps them in ascending order. See src/ops/scan.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"
#include "scan_load.glsl"
#include "wg_scan.glsl"

layout(constant_id = 1) const uint VECS = 4;           // RGBA32UI fetches per invocation
layout(constant_id = 2) const bool PREDICATE = false;  // scan (x != 0) instead of x
layout(constant_id = 3) const bool HAS_OFFSETS = false;
layout(constant_id = 4) const bool COMPACT = false;
layout(constant_id = 5) const bool WRITE_TOTAL = false;

layout(binding = 0) uniform usamplerBuffer src;      // RGBA32UI view over n elements
layout(binding = 1) uniform usamplerBuffer offsets;  // R32UI, one per block (when HAS_OFFSETS)
layout(std430, binding = 2) writeonly buffer Out { uvec4 out4[]; };
layout(std430, binding = 3) writeonly buffer Total { uint total_[]; };

layout(push_constant) uniform Push {
  uint n;
  uint blocks;
} p;

void main() {
  const uint block = esam_flat_group();
  if (block >= p.blocks) return;  // whole workgroups only
  const uint first = (block * gl_WorkGroupSize.x + gl_LocalInvocationID.x) * (4u * VECS);
  uint s = 0u;
  for (uint j = 0u; j < VECS; ++j) {
    const uvec4 x = esam_load_u32x4(src, first + 4u * j, p.n, PREDICATE);
    s += x.x + x.y + x.z + x.w;
  }
  uint prefix = wg_exclusive_sum(s);
  if (HAS_OFFSETS) prefix += texelFetch(offsets, int(block)).x;
  // Second pass: fetch the elements again instead of keeping 4·VECS of them live across the barrier
  // (texel fetches are cheap on lavapipe).
  for (uint j = 0u; j < VECS; ++j) {
    const uint e = first + 4u * j;
    const uvec4 x = esam_load_u32x4(src, e, p.n, PREDICATE);
    const uvec4 excl = uvec4(prefix) + uvec4(0u, x.x, x.x + x.y, x.x + x.y + x.z);
    if (COMPACT) {
      if (x.x != 0u) out4[excl.x >> 2u][excl.x & 3u] = e;
      if (x.y != 0u) out4[excl.y >> 2u][excl.y & 3u] = e + 1u;
      if (x.z != 0u) out4[excl.z >> 2u][excl.z & 3u] = e + 2u;
      if (x.w != 0u) out4[excl.w >> 2u][excl.w & 3u] = e + 3u;
    } else {
      if (e + 4u <= p.n) {
        out4[e >> 2u] = excl;
      } else {  // the last, partial vector: only the elements before n
        for (uint c = 0u; e + c < p.n; ++c) out4[e >> 2u][c] = excl[c];
      }
    }
    prefix = excl.w + x.w;
  }
  if (WRITE_TOTAL && gl_LocalInvocationID.x == gl_WorkGroupSize.x - 1u) total_[0] = prefix;
}
