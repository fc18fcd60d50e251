#version 450
// Start of every segment in ascending-sorted segment ids: start[id[i]] = i where id[i] differs from
// id[i − 1], and start[S] = n. Segments must be contiguous 0..S−1 and non-empty (checked on the host).
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform usamplerBuffer Sorted;  // [n] ascending ids
layout(std430, binding = 1) writeonly buffer Out { int start[]; };  // [S + 1]

layout(push_constant) uniform Push { uint n, S; } p;

void main() {
  const uint i = esam_flat_invocation();
  if (i > p.n) return;
  if (i == p.n) {
    start[p.S] = int(p.n);
    return;
  }
  const uint id = texelFetch(Sorted, int(i)).x;
  if (id < p.S && (i == 0u || texelFetch(Sorted, int(i) - 1).x != id)) start[id] = int(i);
}
