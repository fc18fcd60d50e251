#version 450
// Segment reduction, step 2 (output-stationary): one invocation per (segment, 4 columns). The rows of
// segment s are sorted_rows[lo, hi), where lo and hi are found by binary search of s and s + 1 in the
// sorted keys; the stable sort keeps them in ascending row order, and they are reduced in that order,
// so the result is deterministic. Sums use Kahan compensation (precise, so it is not folded away).
// Empty segments give 0.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 1) const uint OP = 0;       // 0 sum, 1 mean, 2 max (ops::SegmentOp)
layout(constant_id = 2) const bool VEC4 = true;  // C % 4 == 0: one RGBA32F fetch per row

layout(binding = 0) uniform usamplerBuffer sorted_keys;  // R32UI [n], ascending, ids >= S clamped to S
layout(binding = 1) uniform usamplerBuffer sorted_rows;  // R32UI [n], the row of each sorted key
layout(binding = 2) uniform samplerBuffer values;        // RGBA32F (VEC4) or R32F view over [n, C]
layout(std430, binding = 3) writeonly buffer Out { float out_[]; };

layout(push_constant) uniform Push {
  uint n;
  uint segments;
  uint cols;
  uint col4s;  // ceil(C / 4)
} p;

// First position whose key is >= s (n when none).
uint lower_bound(uint s) {
  uint lo = 0u, hi = p.n;
  while (lo < hi) {
    const uint mid = lo + ((hi - lo) >> 1u);
    if (texelFetch(sorted_keys, int(mid)).x < s) lo = mid + 1u;
    else hi = mid;
  }
  return lo;
}

vec4 load_row(uint row, uint c4) {
  if (VEC4) return texelFetch(values, int(row * p.col4s + c4));
  const uint base = row * p.cols, c0 = c4 * 4u, last = p.cols - 1u;
  return vec4(texelFetch(values, int(base + min(c0, last))).x, texelFetch(values, int(base + min(c0 + 1u, last))).x,
              texelFetch(values, int(base + min(c0 + 2u, last))).x, texelFetch(values, int(base + min(c0 + 3u, last))).x);
}

void main() {
  const uint id = esam_flat_invocation();
  if (id >= p.segments * p.col4s) return;
  const uint s = id / p.col4s, c4 = id % p.col4s;
  const uint lo = lower_bound(s), hi = lower_bound(s + 1u);

  vec4 result = vec4(0.0);
  if (hi > lo) {
    if (OP == 2u) {
      result = load_row(texelFetch(sorted_rows, int(lo)).x, c4);
      for (uint r = lo + 1u; r < hi; ++r) result = max(result, load_row(texelFetch(sorted_rows, int(r)).x, c4));
    } else {
      precise vec4 sum = vec4(0.0), comp = vec4(0.0);
      for (uint r = lo; r < hi; ++r) {
        precise vec4 y = load_row(texelFetch(sorted_rows, int(r)).x, c4) - comp;
        precise vec4 t = sum + y;
        comp = (t - sum) - y;
        sum = t;
      }
      result = OP == 1u ? sum / float(hi - lo) : sum;
    }
  }
  const uint c0 = c4 * 4u, base = s * p.cols + c0;
  for (uint c = 0u; c < 4u && c0 + c < p.cols; ++c) out_[base + c] = result[c];
}
