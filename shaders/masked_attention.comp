#version 450
// Multi-head scaled dot-product attention with an optional blocked-key mask (PyTorch MHA semantics after
// the input projection, docs/inference.md §5.3): for query row i and head h,
//   s_k = (q_ih / √d) · k_kh,  blocked keys → −∞,  a = softmax_k(s),  out_ih = Σ_k a_k v_kh.
// A row whose keys are all blocked gets zeros (PyTorch would give NaN; ESAM's masks never do this).
// One invocation per (block of QB query rows, head): every key and value texel fetched serves QB queries.
// Two passes over the keys (max, then exp-sum and weighted values), all reads through RGBA32F texels:
// q, k, v rows are addressed by (offset + row · stride) in texels, so the packed q|k|v output of one
// projection GEMM can be read in place.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(constant_id = 1) const uint HD4 = 8u;          // head dim / 4
layout(constant_id = 2) const bool HAS_MASK = false;
layout(constant_id = 3) const uint QB = 1u;           // query rows per invocation (<= MAX_QB)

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
const uint MAX_QB = 4u;

void main() {
  const uint inv = esam_flat_invocation();
  const uint blocks = (p.rows + QB - 1u) / QB;
  if (inv >= blocks * p.heads) return;
  const uint block = inv / p.heads, h = inv - block * p.heads;
  const uint row0 = block * QB, nq = min(QB, p.rows - row0);
  const float NEG_INF = uintBitsToFloat(0xff800000u);

  vec4 q[MAX_QB][MAX_HD4];
  for (uint r = 0u; r < QB; ++r) {
    const int qb = int(p.q_off + min(row0 + r, p.rows - 1u) * p.q_stride + h * HD4);  // surplus rows repeat the last
    for (uint d = 0u; d < HD4; ++d) q[r][d] = texelFetch(Qt, qb + int(d)) / p.scale_div;
  }
  // Whether query r may see key k.
#define OPEN(r, k) (!HAS_MASK || texelFetch(Mask, int(min(row0 + (r), p.rows - 1u) * p.keys + (k))).x == 0u)

  float m[MAX_QB];
  for (uint r = 0u; r < QB; ++r) m[r] = NEG_INF;
  for (uint k = 0u; k < p.keys; ++k) {
    const int kb = int(p.k_off + k * p.k_stride + h * HD4);
    vec4 acc[MAX_QB];
    for (uint r = 0u; r < QB; ++r) acc[r] = vec4(0.0);
    for (uint d = 0u; d < HD4; ++d) {
      const vec4 kv = texelFetch(Kt, kb + int(d));
      for (uint r = 0u; r < QB; ++r) acc[r] = fma(q[r][d], kv, acc[r]);
    }
    for (uint r = 0u; r < QB; ++r)
      if (OPEN(r, k)) m[r] = max(m[r], (acc[r].x + acc[r].y) + (acc[r].z + acc[r].w));
  }

  vec4 out_acc[MAX_QB][MAX_HD4];
  float sum[MAX_QB];
  for (uint r = 0u; r < QB; ++r) {
    sum[r] = 0.0;
    for (uint d = 0u; d < HD4; ++d) out_acc[r][d] = vec4(0.0);
  }
  for (uint k = 0u; k < p.keys; ++k) {
    const int kb = int(p.k_off + k * p.k_stride + h * HD4);
    vec4 acc[MAX_QB];
    for (uint r = 0u; r < QB; ++r) acc[r] = vec4(0.0);
    for (uint d = 0u; d < HD4; ++d) {
      const vec4 kv = texelFetch(Kt, kb + int(d));
      for (uint r = 0u; r < QB; ++r) acc[r] = fma(q[r][d], kv, acc[r]);
    }
    float e[MAX_QB];
    for (uint r = 0u; r < QB; ++r) {
      e[r] = (m[r] != NEG_INF && OPEN(r, k)) ? exp((acc[r].x + acc[r].y) + (acc[r].z + acc[r].w) - m[r]) : 0.0;
      sum[r] += e[r];
    }
    const int vb = int(p.v_off + k * p.v_stride + h * HD4);
    for (uint d = 0u; d < HD4; ++d) {
      const vec4 vv = texelFetch(Vt, vb + int(d));
      for (uint r = 0u; r < QB; ++r) out_acc[r][d] = fma(vec4(e[r]), vv, out_acc[r][d]);
    }
  }
  for (uint r = 0u; r < nq; ++r) {
    const float inv_sum = sum[r] > 0.0 ? 1.0 / sum[r] : 0.0;
    const uint ob = (row0 + r) * p.out_stride + h * HD4;
    for (uint d = 0u; d < HD4; ++d) o[ob + d] = out_acc[r][d] * inv_sum;
  }
}
