#version 450
// Deterministic top-k by rank (docs/inference.md §6): the candidate i (a flattened (query, class) pair) with
// score s_i has rank = #{j : s_j > s_i or (s_j == s_i and j < i)}; candidates with rank < k are written to
// slot rank, so the output is sorted by descending score, ties by ascending index. One invocation per
// candidate, a loop over all candidates (a few thousand at most; checked on the host).
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Probs;  // [Q, C] class probabilities (softmax rows)
layout(std430, binding = 1) writeonly buffer Pair { int pair_out[]; };    // [k] flattened query·classes + class
layout(std430, binding = 2) writeonly buffer Query { int query_out[]; };  // [k]
layout(std430, binding = 3) writeonly buffer Score { float score_out[]; };  // [k]

layout(push_constant) uniform Push {
  uint Q, C, classes, k;  // classes: the first `classes` columns of each row are candidates
} p;

// A NaN score (from non-finite logits) ranks as −∞, so that the order stays total and every slot is written.
float score_of(uint i) {
  const uint q = i / p.classes, c = i - q * p.classes;
  const float s = texelFetch(Probs, int(q * p.C + c)).x;
  return isnan(s) ? uintBitsToFloat(0xff800000u) : s;
}

void main() {
  const uint i = esam_flat_invocation();
  const uint n = p.Q * p.classes;
  if (i >= n) return;
  const float si = score_of(i);
  uint rank = 0u;
  for (uint j = 0u; j < n; ++j) {
    const float sj = score_of(j);
    rank += (sj > si || (sj == si && j < i)) ? 1u : 0u;
  }
  if (rank < p.k) {
    pair_out[rank] = int(i);
    query_out[rank] = int(i / p.classes);
    score_out[rank] = si;
  }
}
