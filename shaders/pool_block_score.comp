#version 450
// Point mask → superpoint attention mask, first half (spec §5.4): score[q, s] = (Σ_{j ∈ P_s} B[q, j] · w_j) / |P_s|
// over the points of superpoint s, read in ascending point order from the points sorted by superpoint
// (Order, with segment s at [Start[s], Start[s + 1])). One invocation per (q, s).
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform usamplerBuffer Blocked;  // [Q, N] 0/1, rows already unblock-fixed
layout(binding = 1) uniform samplerBuffer W;         // [N]
layout(binding = 2) uniform isamplerBuffer Order;    // [N] point indices sorted by superpoint
layout(binding = 3) uniform isamplerBuffer Start;    // [M + 1]
layout(std430, binding = 4) writeonly buffer Out { float score[]; };  // [Q, M]

layout(push_constant) uniform Push { uint Q, M, N; } p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.Q * p.M) return;
  const uint q = i / p.M, s = i - q * p.M;
  const int b = texelFetch(Start, int(s)).x, e = texelFetch(Start, int(s) + 1).x;
  const int row = int(q * p.N);
  float sum = 0.0;
  for (int k = b; k < e; ++k) {
    const int j = texelFetch(Order, k).x;
    sum += float(texelFetch(Blocked, row + j).x) * texelFetch(W, j).x;
  }
  score[i] = e > b ? sum / float(e - b) : 0.0;
}
