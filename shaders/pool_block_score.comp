#version 450
// Point mask → superpoint attention mask, first half (docs/inference.md §5.4), straight from the point-level logits:
// B[q, j] = sigmoid(L[q, j]) < 0.5, except in rows where every point is blocked (then B = 0: the
// row-unblock rule of docs/inference.md §5.2, detected from the row maximum because sigmoid is monotone), and
// score[q, s] = (Σ_{j ∈ P_s} B[q, j] · w_j) / |P_s| over the points of superpoint s, read in ascending point
// order from the points sorted by superpoint (Order, segment s at [Start[s], Start[s + 1])).
// One invocation per (q, s).
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"
#include "common.glsl"

layout(binding = 0) uniform samplerBuffer Logits;  // [Q, N]
layout(binding = 1) uniform samplerBuffer RowMax;  // [Q]
layout(binding = 2) uniform samplerBuffer W;       // [N]
layout(binding = 3) uniform isamplerBuffer Order;  // [N] point indices sorted by superpoint
layout(binding = 4) uniform isamplerBuffer Start;  // [M + 1]
layout(std430, binding = 5) writeonly buffer Out { float score[]; };  // [Q, M]

layout(push_constant) uniform Push { uint Q, M, N; } p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.Q * p.M) return;
  const uint q = i / p.M, s = i - q * p.M;
  const int b = texelFetch(Start, int(s)).x, e = texelFetch(Start, int(s) + 1).x;
  float sum = 0.0;
  if (!(esam_sigmoid(texelFetch(RowMax, int(q)).x) < 0.5)) {  // else: a fully blocked row counts as open
    const int row = int(q * p.N);
    for (int k = b; k < e; ++k) {
      const int j = texelFetch(Order, k).x;
      if (esam_sigmoid(texelFetch(Logits, row + j).x) < 0.5) sum += texelFetch(W, j).x;
    }
  }
  score[i] = e > b ? sum / float(e - b) : 0.0;
}
