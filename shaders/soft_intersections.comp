#version 450
// Soft mask intersections of matrix NMS (docs/inference.md §6): inter[a, b] = Σ_j P[a, j] · P[b, j] over the N
// points, Kahan-compensated in ascending point order (a plain fp32 GEMM over 20,000 terms drifts by ~1e-5,
// which 1 − IoU amplifies). One invocation per (a, b); VEC4 (N % 4 == 0) reads RGBA texels, four
// compensated partial sums combined at the end.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(constant_id = 1) const bool VEC4 = true;

layout(binding = 0) uniform samplerBuffer P;  // [K, N]
layout(std430, binding = 1) writeonly buffer Out { float inter[]; };  // [K, K]

layout(push_constant) uniform Push { uint K, N; } p;

void kahan_add(inout vec4 s, inout vec4 c, vec4 x) {
  precise vec4 y = x - c;
  precise vec4 t = s + y;
  c = (t - s) - y;
  s = t;
}

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.K * p.K) return;
  const uint a = i / p.K, b = i - a * p.K;
  vec4 s = vec4(0.0), c = vec4(0.0);
  if (VEC4) {
    const int n4 = int(p.N / 4u), ra = int(a) * n4, rb = int(b) * n4;
    for (int j = 0; j < n4; ++j) kahan_add(s, c, texelFetch(P, ra + j) * texelFetch(P, rb + j));
  } else {
    const int n = int(p.N), ra = int(a) * n, rb = int(b) * n;
    for (int j = 0; j < n; ++j) kahan_add(s, c, vec4(texelFetch(P, ra + j).x * texelFetch(P, rb + j).x, 0.0, 0.0, 0.0));
  }
  precise float lo = (s.x - c.x) + (s.y - c.y);
  precise float hi = (s.z - c.z) + (s.w - c.w);
  inter[i] = lo + hi;
}
