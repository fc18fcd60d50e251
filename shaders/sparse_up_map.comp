#version 450
// Transposed stride-2, K = 2 map onto a given fine set (docs/inference.md §3.2, §14.3): fine p at stride s has the
// single coarse source q = p & ~(2s - 1) with kernel index k from i = (p - q) / s; its row of 8 is -1
// except neighbors[p * 8 + k] = row of q in the coarse set (-1 if the coarse set lacks q).
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Keys;   // RGBA32I, coarse coordinates
layout(binding = 1) uniform usamplerBuffer Table;  // R32UI, hash of the coarse coordinates
layout(binding = 2) uniform isamplerBuffer Fine;   // RGBA32I [n]
layout(std430, binding = 3) writeonly buffer Neighbors { ivec4 neighbors4[]; };

#include "sparse_hash.glsl"

layout(push_constant) uniform Push {
  uint n;
  int keep;
  int log2s;
  uint mask;
} p;

void main() {
  const uint j = esam_flat_invocation();
  if (j >= p.n) return;
  const ivec3 c = texelFetch(Fine, int(j)).xyz;
  const ivec3 q = c & p.keep;
  const ivec3 i = ((c - q) >> p.log2s) & 1;
  const int k = i.x + 2 * i.y + 4 * i.z;
  const int r = esam_hash_find(q, p.mask);
  ivec4 lo = ivec4(-1), hi = ivec4(-1);
  if (k < 4) lo[k] = r; else hi[k - 4] = r;
  neighbors4[2u * j] = lo;
  neighbors4[2u * j + 1u] = hi;
}
