#version 450
// Submanifold kernel map (odd K, centred offsets (i - K/2) · step, x fastest) over a set of unique
// coordinates: rows[o * VOL + k] = row of coords[o] + offset_k, or -1. Offsets k and VOL - 1 - k are
// opposite, so one lookup fills both entries (j = row of c_o + off_k means o = row of c_j + off_{VOL-1-k}):
// an invocation looks up the lower half of its row's offsets and writes the found partners' upper-half
// entries; the centre is the row itself. Each entry has one writer. The table must be prefilled with -1.
// Half the lookups of one lookup per entry, and one coordinate fetch per row instead of per entry.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 3) const uint K = 3;
const uint VOL = K * K * K;
const uint HALF = VOL / 2u;
const int CENTRE = int(K / 2u);

layout(binding = 0) uniform isamplerBuffer Keys;   // RGBA32I [n]: the coordinates (queries and keys)
layout(binding = 1) uniform usamplerBuffer Table;  // R32UI [capacity]
layout(std430, binding = 2) buffer Out { int rows[]; };

#include "sparse_hash.glsl"

layout(push_constant) uniform Push {
  uint n;
  int step;   // dilation * tensor stride
  uint mask;  // capacity - 1
} p;

void main() {
  const uint o = esam_flat_invocation();
  if (o >= p.n) return;
  const ivec3 c = texelFetch(Keys, int(o)).xyz;
  rows[o * VOL + HALF] = int(o);
  for (uint k = 0u; k < HALF; ++k) {
    const ivec3 i = ivec3(int(k % K), int((k / K) % K), int(k / (K * K)));
    const int r = esam_hash_find(c + (i - CENTRE) * p.step, p.mask);
    rows[o * VOL + k] = r;
    // The partner's entry, or (none found) this entry again with the same -1: an unconditional store, as
    // llvmpipe scalarises stores lane by lane and a data-dependent mask makes each lane's branch a coin toss.
    rows[r >= 0 ? uint(r) * VOL + (VOL - 1u - k) : o * VOL + k] = r >= 0 ? int(o) : -1;
  }
}
