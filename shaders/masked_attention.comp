#version 450
// Multi-head scaled dot-product attention with an optional blocked-key mask (PyTorch MHA semantics after
// the input projection, spec §5.3): for query row i and head h,
//   s_k = (q_ih / √d) · k_kh,  blocked keys → −∞,  a = softmax_k(s),  out_ih = Σ_k a_k v_kh.
// A row whose keys are all blocked gets zeros (PyTorch would give NaN; ESAM's masks never do this).
// One invocation per (query, head); two passes over the keys (max, then exp-sum and weighted values), all
// reads through RGBA32F texels: q, k, v rows are addressed by (offset + row · stride) in texels, so the packed
// q|k|v output of one projection GEMM can be read in place.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(constant_id = 1) const uint HD4 = 8u;          // head dim / 4
layout(constant_id = 2) const bool HAS_MASK = false;

layout(binding = 0) uniform samplerBuffer Qt;
layout(binding = 1) uniform samplerBuffer Kt;
layout(binding = 2) uniform samplerBuffer Vt;
layout(binding = 3) uniform usamplerBuffer Mask;  // [rows, keys] u32, nonzero = blocked
layout(std430, binding = 4) writeonly buffer Out { vec4 o[]; };  // [rows, out_stride4] texels

layout(push_constant) uniform Push {
  uint rows, keys, heads;
  uint q_off, q_stride, k_off, k_stride, v_off, v_stride, out_stride;  // in texels (4 floats)
  float scale_div;                                                       // √head_dim
} p;

const uint MAX_HD4 = 16u;  // head dim <= 64 (checked on the host)

void main() {
  const uint inv = esam_flat_invocation();
  if (inv >= p.rows * p.heads) return;
  const uint row = inv / p.heads, h = inv - row * p.heads;
  vec4 q[MAX_HD4];
  const int qb = int(p.q_off + row * p.q_stride + h * HD4);
  for (uint d = 0u; d < HD4; ++d) q[d] = texelFetch(Qt, qb + int(d)) / p.scale_div;
  const int mrow = int(row * p.keys);
  const float NEG_INF = uintBitsToFloat(0xff800000u);

  float m = NEG_INF;
  for (uint k = 0u; k < p.keys; ++k) {
    if (HAS_MASK && texelFetch(Mask, mrow + int(k)).x != 0u) continue;
    const int kb = int(p.k_off + k * p.k_stride + h * HD4);
    vec4 acc = vec4(0.0);
    for (uint d = 0u; d < HD4; ++d) acc = fma(q[d], texelFetch(Kt, kb + int(d)), acc);
    m = max(m, (acc.x + acc.y) + (acc.z + acc.w));
  }

  vec4 out_acc[MAX_HD4];
  for (uint d = 0u; d < HD4; ++d) out_acc[d] = vec4(0.0);
  float sum = 0.0;
  if (m != NEG_INF) {
    for (uint k = 0u; k < p.keys; ++k) {
      if (HAS_MASK && texelFetch(Mask, mrow + int(k)).x != 0u) continue;
      const int kb = int(p.k_off + k * p.k_stride + h * HD4);
      vec4 acc = vec4(0.0);
      for (uint d = 0u; d < HD4; ++d) acc = fma(q[d], texelFetch(Kt, kb + int(d)), acc);
      const float e = exp((acc.x + acc.y) + (acc.z + acc.w) - m);
      sum += e;
      const int vb = int(p.v_off + k * p.v_stride + h * HD4);
      for (uint d = 0u; d < HD4; ++d) out_acc[d] = fma(vec4(e), texelFetch(Vt, vb + int(d)), out_acc[d]);
    }
  }
  const float inv_sum = sum > 0.0 ? 1.0 / sum : 0.0;
  const uint ob = row * p.out_stride + h * HD4;
  for (uint d = 0u; d < HD4; ++d) o[ob + d] = out_acc[d] * inv_sum;
}
