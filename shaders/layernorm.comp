#version 450
// LayerNorm over the last dim of [rows, C] with the biased variance, as PyTorch defines it, in two passes
// over the row: the mean m, then the deviations d = x − m, from which the "corrected two-pass" formulas
// (Chan, Golub & LeVeque) give δ = Σd / C and var = Σd² / C − δ². δ repairs the rounding error of m
// (large for rows with a big common offset) without rounding m + δ back to a float: the output is
// y = ((x − m) − δ) · rstd · γ + β. See rows.glsl for the lane layout. Each lane only reads and writes
// its own units, so out may alias x.
layout(local_size_x_id = 0) in;
#include "rows.glsl"

layout(constant_id = 2) const bool VEC4 = false;  // C % 4 == 0: RGBA32F texels
layout(constant_id = 3) const bool HAS_GAMMA = false;
layout(constant_id = 4) const bool HAS_BETA = false;

layout(binding = 0) uniform samplerBuffer X;
layout(binding = 1) uniform samplerBuffer Gamma;
layout(binding = 2) uniform samplerBuffer Beta;
layout(std430, binding = 3) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint rows, C;
  float eps;
} p;

// One unit as a vec4 (the scalar path gives (x, 0, 0, 0)), so both paths accumulate the same way.
vec4 fetch_unit(int base, uint u) {
  return VEC4 ? texelFetch(X, base + int(u)) : vec4(texelFetch(X, base + int(u)).x, 0.0, 0.0, 0.0);
}

void main() {
  const uint row = esam_row();
  const uint lane = esam_row_lane();
  const uint units = row < p.rows ? (VEC4 ? p.C >> 2 : p.C) : 0u;  // surplus rows: no loads, still in the barriers
  const int base = int(row * units);

  vec4 s = vec4(0.0);
  for (uint u = lane; u < units; u += LANES) s += fetch_unit(base, u);
  const float mean = esam_row_sum((s.x + s.y) + (s.z + s.w)) / float(p.C);

  vec4 sd = vec4(0.0), q = vec4(0.0);
  for (uint u = lane; u < units; u += LANES) {
    vec4 d = fetch_unit(base, u) - mean;
    if (!VEC4) d.yzw = vec3(0.0);  // the scalar path's padding lanes
    sd += d;
    q = fma(d, d, q);
  }
  const float delta = esam_row_sum((sd.x + sd.y) + (sd.z + sd.w)) / float(p.C);
  const float msq = esam_row_sum((q.x + q.y) + (q.z + q.w)) / float(p.C);
  const float var = max(msq - delta * delta, 0.0);
  const float rstd = 1.0 / sqrt(var + p.eps);
  if (row >= p.rows) return;  // no barriers below

  for (uint u = lane; u < units; u += LANES) {
    if (VEC4) {
      vec4 y = ((texelFetch(X, base + int(u)) - mean) - delta) * rstd;
      if (HAS_GAMMA) y *= texelFetch(Gamma, int(u));
      if (HAS_BETA) y += texelFetch(Beta, int(u));
      o[uint(base) + u] = y;
    } else {
      float y = ((texelFetch(X, base + int(u)).x - mean) - delta) * rstd;
      if (HAS_GAMMA) y *= texelFetch(Gamma, int(u)).x;
      if (HAS_BETA) y += texelFetch(Beta, int(u)).x;
      const uint e = uint(base) + u;
      o[e >> 2][e & 3u] = y;
    }
  }
}
