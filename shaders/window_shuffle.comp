#version 450
// Window partition / reverse for windowed attention over a channels-last map [B, H, W, C] (units of 4
// channels as RGBA32F texels when VEC4, else single channels). The map is padded with zeros at the bottom
// and right to nh·win × nw·win; window (b, wy, wx) is row b·nh·nw + wy·nw + wx of the windows tensor
// [B·nh·nw, win·win, C], token (ty, tx) its row ty·win + tx.
//   partition: one invocation per unit of the windows tensor (zero for padded tokens).
//   reverse:   one invocation per unit of the map, plus the residual at the same place if given (each
//              invocation reads its residual unit before writing it, so the residual may be the output).
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x_id = 0) in;
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const bool REVERSE = false;
layout(constant_id = 2) const bool VEC4 = true;
layout(constant_id = 3) const bool HAS_RESIDUAL = false;

layout(binding = 0) uniform samplerBuffer Src;
layout(binding = 1) uniform samplerBuffer Residual;
layout(std430, binding = 2) writeonly buffer Out { vec4 o[]; };

layout(push_constant) uniform Push {
  uint total, units, H, W, win, nh, nw;  // units per pixel / token: C / 4 (VEC4) or C
  uint u_magic, u_shift;
  uint a_magic, a_shift, a;  // partition: win·win (tokens); reverse: W
  uint b_magic, b_shift, b;  // partition: nw; reverse: H
  uint c_magic, c_shift, c;  // partition: nh; reverse: unused
  uint win_magic, win_shift;
} p;

vec4 load(samplerBuffer t, uint unit) { return VEC4 ? texelFetch(t, int(unit)) : vec4(texelFetch(t, int(unit)).x); }

void main() {
  const uint inv = esam_flat_invocation();
  if (inv >= p.total) return;
  const uint pix = esam_fast_div(inv, p.u_magic, p.u_shift);
  const uint u = inv - pix * p.units;
  const uint win2 = p.win * p.win;
  vec4 r = vec4(0.0);
  if (!REVERSE) {
    const uint w = esam_fast_div(pix, p.a_magic, p.a_shift);
    const uint t = pix - w * win2;
    const uint w1 = esam_fast_div(w, p.b_magic, p.b_shift);
    const uint wx = w - w1 * p.nw;
    const uint b = esam_fast_div(w1, p.c_magic, p.c_shift);
    const uint wy = w1 - b * p.nh;
    const uint ty = esam_fast_div(t, p.win_magic, p.win_shift);
    const uint y = wy * p.win + ty, x = wx * p.win + (t - ty * p.win);
    if (y < p.H && x < p.W) r = load(Src, ((b * p.H + y) * p.W + x) * p.units + u);
  } else {
    const uint yb = esam_fast_div(pix, p.a_magic, p.a_shift);
    const uint x = pix - yb * p.W;
    const uint b = esam_fast_div(yb, p.b_magic, p.b_shift);
    const uint y = yb - b * p.H;
    const uint wy = esam_fast_div(y, p.win_magic, p.win_shift), wx = esam_fast_div(x, p.win_magic, p.win_shift);
    const uint t = (y - wy * p.win) * p.win + (x - wx * p.win);
    r = load(Src, (((b * p.nh + wy) * p.nw + wx) * win2 + t) * p.units + u);
    if (HAS_RESIDUAL) r += load(Residual, inv);
  }
  if (VEC4) {
    o[inv] = r;
  } else {
    o[inv >> 2][inv & 3u] = r.x;
  }
}
