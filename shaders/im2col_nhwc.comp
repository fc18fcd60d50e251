#version 450
// im2col of a channels-last map for conv2d_nhwc: row m = (b, oy, ox) of the output, column
// k = (ky·kw + kx)·Cin + ci (tap-major, so that 4 consecutive columns are 4 consecutive channels of one
// input pixel when Cin % 4 == 0), zero for taps in the padding and for the columns K..Kp−1 that pad a
// row to a multiple of 4. Writes rows row0 .. row0 + rows − 1 into a dense [rows, Kp] block, one RGBA
// texel (4 columns) per invocation; the flat invocation index is the texel index.
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x_id = 0) in;
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const bool VEC4 = true;  // Cin % 4 == 0: x read as RGBA32F texels

layout(binding = 0) uniform samplerBuffer X;
layout(std430, binding = 1) writeonly buffer Cols { vec4 cols[]; };

layout(push_constant) uniform Push {
  uint total;                 // texels to write: rows · Kp / 4
  uint H, W, Cin, Ho, Wo, kw, stride, pad, K, row0;
  uint kp4_magic, kp4_shift, kp4;
  uint wo_magic, wo_shift, ho_magic, ho_shift;
  uint cin_magic, cin_shift, kw_magic, kw_shift;
} p;

void main() {
  const uint inv = esam_flat_invocation();
  if (inv >= p.total) return;
  const uint mr = esam_fast_div(inv, p.kp4_magic, p.kp4_shift);
  const uint t = inv - mr * p.kp4;
  const uint m = p.row0 + mr;
  const uint bo = esam_fast_div(m, p.wo_magic, p.wo_shift);
  const uint ox = m - bo * p.Wo;
  const uint b = esam_fast_div(bo, p.ho_magic, p.ho_shift);
  const uint oy = bo - b * p.Ho;
  const int iy0 = int(oy * p.stride) - int(p.pad), ix0 = int(ox * p.stride) - int(p.pad);
  vec4 r = vec4(0.0);
  if (VEC4) {
    const uint k = 4u * t;
    if (k < p.K) {
      const uint tap = esam_fast_div(k, p.cin_magic, p.cin_shift);
      const uint ci = k - tap * p.Cin;
      const uint ky = esam_fast_div(tap, p.kw_magic, p.kw_shift);
      const int iy = iy0 + int(ky), ix = ix0 + int(tap - ky * p.kw);
      if (iy >= 0 && iy < int(p.H) && ix >= 0 && ix < int(p.W))
        r = texelFetch(X, int((((b * p.H + uint(iy)) * p.W + uint(ix)) * p.Cin + ci) >> 2));
    }
  } else {
    [[unroll]] for (uint c = 0u; c < 4u; ++c) {
      const uint k = 4u * t + c;
      if (k >= p.K) break;
      const uint tap = esam_fast_div(k, p.cin_magic, p.cin_shift);
      const uint ci = k - tap * p.Cin;
      const uint ky = esam_fast_div(tap, p.kw_magic, p.kw_shift);
      const int iy = iy0 + int(ky), ix = ix0 + int(tap - ky * p.kw);
      if (iy >= 0 && iy < int(p.H) && ix >= 0 && ix < int(p.W))
        r[c] = texelFetch(X, int(((b * p.H + uint(iy)) * p.W + uint(ix)) * p.Cin + ci)).x;
    }
  }
  cols[inv] = r;
}
