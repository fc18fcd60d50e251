#version 450
// Depthwise 2D convolution over a channels-last map [B, H, W, C] with zero padding and a fused bias and
// epilogue: out[b, oy, ox, c] = epi(bias[c] + Σ_{ky,kx} x[b, oy·S + ky − pad, ox·S + kx − pad, c] · w[c, ky, kx]).
// One invocation per (b, oy, PX consecutive ox, 4 consecutive channels); consecutive invocations are
// consecutive channel groups of the same pixels. The input row segment of each tap row is fetched once
// and serves all PX outputs. Kernel size, stride and PX are specialization constants, so every loop is
// unrolled. VEC4: C % 4 == 0, x is read as RGBA32F texels and the weight as RGBA32F texels of its
// transposed copy [KH·KW, C] (see conv_weight_pack.comp); otherwise both R32F with the channels bounded.
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x_id = 0) in;
#include "common.glsl"
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const uint KH = 3u;
layout(constant_id = 2) const uint KW = 3u;
layout(constant_id = 3) const uint STRIDE = 1u;
layout(constant_id = 4) const uint PX = 8u;
layout(constant_id = 5) const bool VEC4 = true;
layout(constant_id = 6) const bool HAS_BIAS = false;
layout(constant_id = 7) const uint EPILOGUE = 0u;
const uint NX = (PX - 1u) * STRIDE + KW;  // input columns read per tap row

layout(binding = 0) uniform samplerBuffer X;
layout(binding = 1) uniform samplerBuffer Wt;    // [C, KH·KW], or [KH·KW, C] when VEC4
layout(binding = 2) uniform samplerBuffer Bias;  // [C]
layout(std430, binding = 3) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint total, H, W, C, Ho, Wo, pad;
  uint cg, cg_magic, cg_shift;  // channel groups of 4 = ceil(C / 4)
  uint xb, xb_magic, xb_shift;  // blocks of PX output columns
  uint ho_magic, ho_shift;
} p;

// Channels 4·g .. 4·g + 3 of input pixel (b, iy, ix); the pixel is inside the map.
vec4 load_x(uint pix, uint g) {
  if (VEC4) return texelFetch(X, int(pix * p.cg + g));
  vec4 r = vec4(0.0);
  [[unroll]] for (uint c = 0u; c < 4u; ++c)
    if (4u * g + c < p.C) r[c] = texelFetch(X, int(pix * p.C + 4u * g + c)).x;
  return r;
}

void main() {
  const uint inv = esam_flat_invocation();
  if (inv >= p.total) return;
  const uint pr = esam_fast_div(inv, p.cg_magic, p.cg_shift);
  const uint g = inv - pr * p.cg;
  const uint rr = esam_fast_div(pr, p.xb_magic, p.xb_shift);
  const uint ox0 = (pr - rr * p.xb) * PX;
  const uint b = esam_fast_div(rr, p.ho_magic, p.ho_shift);
  const uint oy = rr - b * p.Ho;

  vec4 w[KH * KW];
  [[unroll]] for (uint t = 0u; t < KH * KW; ++t) {
    if (VEC4) {
      w[t] = texelFetch(Wt, int(t * p.cg + g));
    } else {
      w[t] = vec4(0.0);
      [[unroll]] for (uint c = 0u; c < 4u; ++c)
        if (4u * g + c < p.C) w[t][c] = texelFetch(Wt, int((4u * g + c) * (KH * KW) + t)).x;
    }
  }
  vec4 bias = vec4(0.0);
  if (HAS_BIAS) [[unroll]] for (uint c = 0u; c < 4u; ++c)
    if (4u * g + c < p.C) bias[c] = texelFetch(Bias, int(4u * g + c)).x;

  vec4 acc[PX];
  [[unroll]] for (uint i = 0u; i < PX; ++i) acc[i] = vec4(0.0);
  const int ix0 = int(ox0 * STRIDE) - int(p.pad);
  [[unroll]] for (uint ky = 0u; ky < KH; ++ky) {
    const int iy = int(oy * STRIDE + ky) - int(p.pad);
    if (iy < 0 || iy >= int(p.H)) continue;
    const uint row = (b * p.H + uint(iy)) * p.W;
    vec4 xr[NX];
    [[unroll]] for (uint i = 0u; i < NX; ++i) {
      const int ix = ix0 + int(i);
      xr[i] = (ix >= 0 && ix < int(p.W)) ? load_x(row + uint(ix), g) : vec4(0.0);
    }
    [[unroll]] for (uint i = 0u; i < PX; ++i)
      [[unroll]] for (uint kx = 0u; kx < KW; ++kx) acc[i] = fma(w[ky * KW + kx], xr[i * STRIDE + kx], acc[i]);
  }

  [[unroll]] for (uint i = 0u; i < PX; ++i) {
    const uint ox = ox0 + i;
    if (ox >= p.Wo) break;
    vec4 y;
    [[unroll]] for (uint c = 0u; c < 4u; ++c) y[c] = esam_epilogue(acc[i][c] + bias[c], EPILOGUE);
    const uint pix = (b * p.Ho + oy) * p.Wo + ox;
    if (VEC4) {
      o[pix * p.cg + g] = y;
    } else {
      [[unroll]] for (uint c = 0u; c < 4u; ++c) {
        const uint e = pix * p.C + 4u * g + c;
        if (4u * g + c < p.C) o[e >> 2][e & 3u] = y[c];
      }
    }
  }
}
