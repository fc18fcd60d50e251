#version 450
// Inserts rows 0..n-1 of Keys into the table. A row claims an EMPTY slot with atomicCompSwap; when the
// slot already holds a row with the same coordinate it keeps the smaller row (atomicMin), so duplicates
// always resolve to their smallest row whatever the thread timing. A slot's coordinate never changes once
// claimed, so no coordinate can end up in two slots. Rows that find no slot in a full turn count into
// overflow[0]. See src/sparse/sparse_hash.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#define ESAM_HASH_NO_FIND
#include "flat_grid.glsl"

layout(binding = 0) uniform isamplerBuffer Keys;  // RGBA32I [n]
layout(std430, binding = 1) buffer Table { uint table[]; };
layout(std430, binding = 2) buffer Overflow { uint overflow[]; };

#include "sparse_hash.glsl"

layout(push_constant) uniform Push {
  uint n;
  uint mask;  // capacity - 1
} p;

void main() {
  const uint row = esam_flat_invocation();
  if (row >= p.n) return;
  const ivec3 c = texelFetch(Keys, int(row)).xyz;
  uint s = esam_coord_hash(c) & p.mask;
  for (uint probe = 0u; probe <= p.mask; ++probe) {
    const uint old = atomicCompSwap(table[s], ESAM_HASH_EMPTY, row);
    if (old == ESAM_HASH_EMPTY) return;
    if (texelFetch(Keys, int(old)).xyz == c) {
      atomicMin(table[s], row);
      return;
    }
    s = (s + 1u) & p.mask;
  }
  atomicAdd(overflow[0], 1u);
}
