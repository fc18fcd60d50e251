#version 450
// Row softmax over [rows, C] with an optional mask (u8, nonzero = masked = -inf logit). Three passes over
// the row (see rows.glsl for the lane layout): max of the unmasked entries, sum of exp(x - max), write.
// Masked entries get 0; a row whose unmasked maximum is -inf (fully masked, or only -inf logits) gets all
// zeros. Each lane only ever reads and writes its own units, so the output may alias x.
layout(local_size_x_id = 0) in;
#include "rows.glsl"

layout(constant_id = 2) const bool VEC4 = false;  // C % 4 == 0: RGBA32F logits, RGBA8UI mask
layout(constant_id = 3) const bool HAS_MASK = false;

layout(binding = 0) uniform samplerBuffer X;
layout(binding = 1) uniform usamplerBuffer Mask;
layout(std430, binding = 2) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint rows, C;
} p;

void main() {
  const uint row = esam_row();
  const uint lane = esam_row_lane();
  const bool store = row < p.rows;
  const uint units = store ? (VEC4 ? p.C >> 2 : p.C) : 0u;  // surplus rows: no loads, still in the barriers
  const int base = int(row * units);
  const float NEG_INF = uintBitsToFloat(0xff800000u);

  float m = NEG_INF;
  for (uint u = lane; u < units; u += LANES) {
    if (VEC4) {
      const vec4 v = texelFetch(X, base + int(u));
      const uvec4 k = HAS_MASK ? texelFetch(Mask, base + int(u)) : uvec4(0u);
      for (uint j = 0u; j < 4u; ++j)
        if (k[j] == 0u) m = esam_max_nan(m, v[j]);
    } else {
      const bool masked = HAS_MASK && texelFetch(Mask, base + int(u)).x != 0u;
      if (!masked) m = esam_max_nan(m, texelFetch(X, base + int(u)).x);
    }
  }
  m = esam_row_max(m);
  const bool empty = m == NEG_INF;
  const float shift = empty ? 0.0 : m;  // keeps exp() finite; the row is zeroed anyway

  float s = 0.0;
  for (uint u = lane; u < units; u += LANES) {
    if (VEC4) {
      const vec4 v = texelFetch(X, base + int(u));
      const uvec4 k = HAS_MASK ? texelFetch(Mask, base + int(u)) : uvec4(0u);
      for (uint j = 0u; j < 4u; ++j) s += k[j] == 0u ? exp(v[j] - shift) : 0.0;
    } else {
      const bool masked = HAS_MASK && texelFetch(Mask, base + int(u)).x != 0u;
      if (!masked) s += exp(texelFetch(X, base + int(u)).x - shift);
    }
  }
  s = esam_row_sum(s);
  if (!store) return;  // no barriers below

  for (uint u = lane; u < units; u += LANES) {
    if (VEC4) {
      const vec4 v = texelFetch(X, base + int(u));
      const uvec4 k = HAS_MASK ? texelFetch(Mask, base + int(u)) : uvec4(0u);
      vec4 y;
      for (uint j = 0u; j < 4u; ++j) y[j] = (empty || k[j] != 0u) ? 0.0 : exp(v[j] - shift) / s;
      o[uint(base) + u] = y;
    } else {
      const bool masked = HAS_MASK && texelFetch(Mask, base + int(u)).x != 0u;
      const float y = (empty || masked) ? 0.0 : exp(texelFetch(X, base + int(u)).x - shift) / s;
      const uint e = uint(base) + u;
      o[e >> 2][e & 3u] = y;
    }
  }
}
