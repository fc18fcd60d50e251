#version 450
// Pre-pass of the sparse convolution: for every block of P output rows and every kernel index k, the
// present (input row, local output row) pairs in ascending row order, and their count. The convolution then
// loops over present pairs only: llvmpipe executes `if` bodies under a mask even when no lane is active,
// so a skipped pair would still cost its FMAs (shared/notes/lavapipe.md §4b).
layout(local_size_x_id = 0) in;

layout(binding = 0) uniform isamplerBuffer nbr;  // i32 [n_out, volume]
layout(std430, binding = 1) writeonly buffer Pairs { ivec2 pairs[]; };  // [blocks, volume, P] (src, row)
layout(std430, binding = 2) writeonly buffer Counts { int counts[]; };  // [blocks, volume]

layout(push_constant) uniform Push {
  uint n_out, volume, blocks, identity;
  uint pool;  // P: rows per block (the convolution's pool)
} p;

void main() {
  const uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  if (id >= p.blocks * p.volume) return;
  const uint P = p.pool, b = id / p.volume, k = id - b * p.volume;
  const uint m0 = b * P, rows = min(P, p.n_out - m0);
  int n = 0;
  for (uint r = 0u; r < rows; ++r) {
    const uint m = m0 + r;
    const int s = p.identity != 0u ? int(m) : texelFetch(nbr, int(m * p.volume + k)).x;
    if (s >= 0) {
      pairs[id * P + uint(n)] = ivec2(s, int(r));
      ++n;
    }
  }
  counts[id] = n;
}
