#version 450
// Row reductions over [rows, C] (see rows.glsl for the lane layout):
//   sum     compensated float sum (TwoSum per lane and at every tree level): robust to cancellation
//   max     NaN propagates: a row containing NaN gives NaN
//   argmax  first index of the maximum; a NaN counts as the maximum (its first index wins)
// One u32 output per row: sum and max store their float bits, argmax the column index.
layout(local_size_x_id = 0) in;
#include "rows.glsl"

layout(constant_id = 2) const uint OP = 0u;  // must match ops::RowReduce
layout(constant_id = 3) const bool VEC4 = false;

layout(binding = 0) uniform samplerBuffer X;
layout(std430, binding = 1) writeonly buffer Out { uint o[]; };

layout(push_constant) uniform Push {
  uint rows, C;
} p;

const uint OP_SUM = 0u, OP_MAX = 1u, OP_ARGMAX = 2u;

float acc_v, acc_c;  // running value (sum or max) and, for sums, the compensation
uint acc_i;

void take(float x, uint c) {
  if (OP == OP_SUM) {
    float e;
    esam_two_sum(acc_v, x, acc_v, e);
    acc_c += e;
  }
  if (OP == OP_MAX) acc_v = esam_max_nan(acc_v, x);
  if (OP == OP_ARGMAX && esam_argmax_takes(acc_v, acc_i, x, c)) {
    acc_v = x;
    acc_i = c;
  }
}

void main() {
  const uint row = esam_row();
  const uint lane = esam_row_lane();
  const uint C = row < p.rows ? p.C : 0u;  // surplus rows: no loads, still in the barriers
  acc_v = OP == OP_SUM ? 0.0 : uintBitsToFloat(0xff800000u);  // -inf
  acc_c = 0.0;
  acc_i = 0xffffffffu;
  if (VEC4) {
    const uint C4 = C >> 2;
    const int base = int(row * C4);
    for (uint t = lane; t < C4; t += LANES) {
      const vec4 v = texelFetch(X, base + int(t));
      for (uint j = 0u; j < 4u; ++j) take(v[j], t * 4u + j);
    }
  } else {
    const int base = int(row * C);
    for (uint c = lane; c < C; c += LANES) take(texelFetch(X, base + int(c)).x, c);
  }
  uint result;
  if (OP == OP_SUM) result = floatBitsToUint(esam_row_sum_compensated(acc_v, acc_c));
  else if (OP == OP_MAX) result = floatBitsToUint(esam_row_max(acc_v));
  else result = esam_row_argmax(acc_v, acc_i);
  if (row < p.rows && lane == 0u) o[row] = result;
}
