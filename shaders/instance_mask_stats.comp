#version 450
// Per-instance statistics of the kept mask logits (docs/inference.md §6), one invocation per instance row:
//   P = sigmoid(L) (written, for the soft-intersection GEMM), binary = P > thr (written, 0/1),
//   stats = (Σ P·[L > 0], Σ [L > 0], Σ P, Σ [P > thr]), sums Kahan-compensated in ascending point order.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"
#include "common.glsl"

layout(binding = 0) uniform samplerBuffer Logits;  // [K, N]
layout(std430, binding = 1) writeonly buffer Prob { float prob[]; };    // [K, N]
layout(std430, binding = 2) writeonly buffer Binary { uint bin[]; };    // [K, N]
layout(std430, binding = 3) writeonly buffer Stats { float stats[]; };  // [K, 4]

layout(push_constant) uniform Push { uint K, N; float thr; } p;

void kahan_add(inout float s, inout float c, float x) {
  precise float y = x - c;
  precise float t = s + y;
  c = (t - s) - y;
  s = t;
}

void main() {
  const uint r = esam_flat_invocation();
  if (r >= p.K) return;
  const uint base = r * p.N;
  float pos_p = 0.0, pos_pc = 0.0, area = 0.0, area_c = 0.0;
  uint pos = 0u, kept = 0u;
  for (uint j = 0u; j < p.N; ++j) {
    const float l = texelFetch(Logits, int(base + j)).x;
    const float pj = esam_sigmoid(l);
    prob[base + j] = pj;
    const bool b = pj > p.thr;
    bin[base + j] = b ? 1u : 0u;
    kept += b ? 1u : 0u;
    if (l > 0.0) {
      kahan_add(pos_p, pos_pc, pj);
      ++pos;
    }
    kahan_add(area, area_c, pj);
  }
  stats[4u * r + 0u] = pos_p;
  stats[4u * r + 1u] = float(pos);
  stats[4u * r + 2u] = area;
  stats[4u * r + 3u] = float(kept);
}
