#version 450
// Batched multi-head attention over strided rows with an optional additive bias [heads, queries, keys]:
//   out[b, i, h] = Σ_j softmax_j(scale · q[b, i, h]·k[b, j, h] + bias[h, i, j]) · v[b, j, h].
// One invocation per (batch, head, block of QB query rows); consecutive invocations are consecutive query
// blocks of one (batch, head), so the lanes of a subgroup fetch the same key/value texels. One pass over
// the keys with an online softmax (running max m and sum l; the accumulator is rescaled by exp(m_old − m)),
// so every key and value texel is fetched once per invocation and serves QB queries. The head-dim loops
// are unrolled (specialization constants): only the key loops count towards llvmpipe's loop limit.
// VEC4: offsets, strides and head_dim are multiples of 4 and the operands are read as RGBA32F texels
// (offsets and strides in texels); otherwise R32F with element offsets, the head padded with zeros.
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x_id = 0) in;
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const uint HD4 = 8u;  // ceil(head_dim / 4), <= 16
layout(constant_id = 2) const uint QB = 4u;   // query rows per invocation
layout(constant_id = 3) const bool VEC4 = true;
layout(constant_id = 4) const bool HAS_BIAS = false;
const uint KB = 64u;  // keys per summation block

layout(binding = 0) uniform samplerBuffer Qt;
layout(binding = 1) uniform samplerBuffer Kt;
layout(binding = 2) uniform samplerBuffer Vt;
layout(binding = 3) uniform samplerBuffer Bias;
layout(std430, binding = 4) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint total, queries, keys, head_dim, heads;
  uint qblocks, qblk_magic, qblk_shift, head_magic, head_shift;
  uint q_off, q_bs, q_rs, q_hs;  // texels when VEC4, else elements
  uint k_off, k_bs, k_rs, k_hs;
  uint v_off, v_bs, v_rs, v_hs;
  uint o_off, o_bs, o_rs, o_hs;
  float scale;
} p;

// Texel d of the head row starting at base (zero past head_dim on the scalar path).
vec4 fetch_head(samplerBuffer t, uint base, uint d) {
  if (VEC4) return texelFetch(t, int(base + d));
  vec4 r = vec4(0.0);
  [[unroll]] for (uint c = 0u; c < 4u; ++c)
    if (4u * d + c < p.head_dim) r[c] = texelFetch(t, int(base + 4u * d + c)).x;
  return r;
}

void main() {
  const uint inv = esam_flat_invocation();
  if (inv >= p.total) return;
  const uint bh = esam_fast_div(inv, p.qblk_magic, p.qblk_shift);
  const uint qblk = inv - bh * p.qblocks;
  const uint b = esam_fast_div(bh, p.head_magic, p.head_shift);
  const uint h = bh - b * p.heads;
  const uint i0 = qblk * QB;

  // Surplus rows of the last block repeat the last query (their results are not stored).
  vec4 q[QB * HD4];
  uint qrow[QB];
  [[unroll]] for (uint r = 0u; r < QB; ++r) {
    qrow[r] = min(i0 + r, p.queries - 1u);
    const uint base = p.q_off + b * p.q_bs + qrow[r] * p.q_rs + h * p.q_hs;
    [[unroll]] for (uint d = 0u; d < HD4; ++d) q[r * HD4 + d] = fetch_head(Qt, base, d) * p.scale;
  }

  const float NEG_INF = uintBitsToFloat(0xff800000u);
  float m[QB], l[QB];
  vec4 acc[QB * HD4];
  [[unroll]] for (uint r = 0u; r < QB; ++r) {
    m[r] = NEG_INF;
    l[r] = 0.0;
    [[unroll]] for (uint d = 0u; d < HD4; ++d) acc[r * HD4 + d] = vec4(0.0);
  }

  uint kbase = p.k_off + b * p.k_bs + h * p.k_hs;
  uint vbase = p.v_off + b * p.v_bs + h * p.v_hs;
  uint bias_row[QB];
  [[unroll]] for (uint r = 0u; r < QB; ++r) bias_row[r] = (h * p.queries + qrow[r]) * p.keys;
  // Keys in blocks of KB: a block sums into its own accumulators (lb, accb), which are then folded into
  // (l, acc). Two-level summation keeps the rounding error of long key lists near that of ~2·sqrt(keys) terms.
  for (uint j0 = 0u; j0 < p.keys; j0 += KB) {
    const uint j1 = min(j0 + KB, p.keys);
    float m0[QB], lb[QB];
    vec4 accb[QB * HD4];
    [[unroll]] for (uint r = 0u; r < QB; ++r) {
      m0[r] = m[r];
      lb[r] = 0.0;
      [[unroll]] for (uint d = 0u; d < HD4; ++d) accb[r * HD4 + d] = vec4(0.0);
    }
    for (uint j = j0; j < j1; ++j) {
      vec4 kv[HD4];
      [[unroll]] for (uint d = 0u; d < HD4; ++d) kv[d] = fetch_head(Kt, kbase, d);
      float s[QB];
      [[unroll]] for (uint r = 0u; r < QB; ++r) {
        vec4 t = vec4(0.0);
        [[unroll]] for (uint d = 0u; d < HD4; ++d) t = fma(q[r * HD4 + d], kv[d], t);
        s[r] = (t.x + t.y) + (t.z + t.w);
        if (HAS_BIAS) s[r] += texelFetch(Bias, int(bias_row[r] + j)).x;
      }
      vec4 vv[HD4];
      [[unroll]] for (uint d = 0u; d < HD4; ++d) vv[d] = fetch_head(Vt, vbase, d);
      [[unroll]] for (uint r = 0u; r < QB; ++r) {
        const float mn = max(m[r], s[r]);
        const float c = exp(m[r] - mn);  // 1 unless the maximum grew; 0 for the very first key
        const float e = exp(s[r] - mn);
        lb[r] = fma(lb[r], c, e);
        m[r] = mn;
        [[unroll]] for (uint d = 0u; d < HD4; ++d) accb[r * HD4 + d] = fma(accb[r * HD4 + d], vec4(c), e * vv[d]);
      }
      kbase += p.k_rs;
      vbase += p.v_rs;
    }
    [[unroll]] for (uint r = 0u; r < QB; ++r) {
      const float c = exp(m0[r] - m[r]);  // (l, acc) were relative to the block's starting maximum
      l[r] = fma(l[r], c, lb[r]);
      [[unroll]] for (uint d = 0u; d < HD4; ++d) acc[r * HD4 + d] = fma(acc[r * HD4 + d], vec4(c), accb[r * HD4 + d]);
    }
  }

  [[unroll]] for (uint r = 0u; r < QB; ++r) {
    if (i0 + r >= p.queries) break;
    const float inv_l = 1.0 / l[r];
    const uint base = p.o_off + b * p.o_bs + (i0 + r) * p.o_rs + h * p.o_hs;
    [[unroll]] for (uint d = 0u; d < HD4; ++d) {
      const vec4 y = acc[r * HD4 + d] * inv_l;
      if (VEC4) {
        o[base + d] = y;
      } else {
        [[unroll]] for (uint c = 0u; c < 4u; ++c) {
          const uint e = base + 4u * d + c;
          if (4u * d + c < p.head_dim) o[e >> 2][e & 3u] = y[c];
        }
      }
    }
  }
}
