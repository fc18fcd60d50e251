#version 450
// Row gather and scatter with an i32 index, 4 contiguous elements per invocation (flat index, 2-D grid):
//   gather   out[i, :] = src[idx[i], :]; idx outside [0, rows) gives a zero row
//   scatter  out[idx[i], :] = src[i, :]; idx outside [0, rows) is skipped (indices must be unique)
// The invocation walks the elements of the indexed side ([n, C], n = idx length); `rows` is the row count
// of the other side. VEC4 (C % 4 == 0): one RGBA32F texel and one vec4 store per invocation.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const bool SCATTER = false;
layout(constant_id = 2) const bool VEC4 = false;

layout(binding = 0) uniform samplerBuffer Src;
layout(binding = 1) uniform isamplerBuffer Idx;
layout(std430, binding = 2) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint total;  // n * C
  uint C, c_magic, c_shift;  // row size and its fast_div
  uint rows;
} p;

// Element offset of row `idx[i]` of the other side, or -1 when the index is out of range.
int other_row(uint i) {
  const int k = texelFetch(Idx, int(i)).x;
  return (k >= 0 && uint(k) < p.rows) ? int(uint(k) * p.C) : -1;
}

void main() {
  const uint e0 = esam_flat_invocation() * 4u;
  if (e0 >= p.total) return;
  uint i = esam_fast_div(e0, p.c_magic, p.c_shift), c = e0 - i * p.C;  // one division, then wrap by hand
  if (VEC4) {
    const int b = other_row(i);
    if (SCATTER) {
      if (b >= 0) o[(uint(b) + c) >> 2] = texelFetch(Src, int(e0 >> 2));
    } else {
      o[e0 >> 2] = b >= 0 ? texelFetch(Src, int((uint(b) + c) >> 2)) : vec4(0.0);
    }
    return;
  }
  for (uint j = 0u; j < 4u; ++j) {
    const uint e = e0 + j;
    if (e >= p.total) break;
    const int b = other_row(i);
    if (SCATTER) {
      if (b >= 0) {
        const uint d = uint(b) + c;
        o[d >> 2][d & 3u] = texelFetch(Src, int(e)).x;
      }
    } else {
      o[e >> 2][e & 3u] = b >= 0 ? texelFetch(Src, b + int(c)).x : 0.0;
    }
    if (++c == p.C) {
      c = 0u;
      ++i;
    }
  }
}
