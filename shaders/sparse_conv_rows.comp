#version 450
// Sparse convolution for few input channels (the 5³ input conv on RGB: Cin = 3), MinkowskiEngine semantics
// (docs/inference.md §3.2): out[o] = relu?((Σ_k Σ_c in[nbr[o][k]][c] · W[k][c]) · scale + shift + residual[o]).
// With Cin this small the pair-list kernel spends its time on one read-modify-write of the output row per
// pair (a handful of FMAs each). Here an invocation owns R output rows × 4·TN4 columns in registers, walks
// every kernel offset of the neighbour table directly (no pair lists, no plan) and stores each row once.
// An absent neighbour's input reads as 0 (a select, so whatever row 0 holds), and fma(0, w, s) = s for finite
// weights, so every output element is one fma chain over its present (k, c) in ascending order:
// deterministic without atomics. The lanes span rows; W[k][c] is the same texel for all of them.
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x_id = 0) in;                     // lanes along row groups
layout(constant_id = 3) const uint R = 4;           // rows per invocation
layout(constant_id = 4) const uint TN4 = 8;         // groups of 4 output columns per invocation
layout(constant_id = 7) const bool VEC_OUT = true;  // Cout % 4 == 0: W, scale, shift, residual, out as vec4
layout(constant_id = 8) const bool AFFINE = false;
layout(constant_id = 9) const bool RESIDUAL = false;
layout(constant_id = 10) const bool RELU = false;
layout(constant_id = 11) const uint CIN = 3;        // input channels (the kernel is taken for at most 4)
const uint TN = 4u * TN4;

layout(binding = 0) uniform samplerBuffer feats;   // R32F [n_in, Cin]
layout(binding = 1) uniform samplerBuffer weight;  // [K³, Cin, Cout]
layout(binding = 2) uniform isamplerBuffer nbr;    // R32I [n_out, volume]
layout(binding = 3) uniform samplerBuffer scale;
layout(binding = 4) uniform samplerBuffer shift;
layout(binding = 5) uniform samplerBuffer residual;
layout(std430, binding = 6) buffer Out { vec4 O4[]; };  // [n_out, Cout] (range padded to 16 bytes)

layout(push_constant) uniform Push {
  uint n_out, cout, volume;  // Cin is the constant CIN
} p;

int col4[TN4];  // texel column of group g (clamped into the row; writes skip the clamped groups)
int col[TN];    // scalar column of j (clamped)

#include "sparse_conv_io.glsl"

void main() {
  const uint m0 = (gl_GlobalInvocationID.x + gl_GlobalInvocationID.z * gl_NumWorkGroups.x * gl_WorkGroupSize.x) * R;
  const uint n0 = gl_WorkGroupID.y * TN;
  if (m0 >= p.n_out) return;
  [[unroll]] for (uint g = 0u; g < TN4; ++g) col4[g] = int(min((n0 >> 2) + g, max(p.cout >> 2, 1u) - 1u));
  [[unroll]] for (uint j = 0u; j < TN; ++j) col[j] = int(min(n0 + j, p.cout - 1u));

  int row[R];  // the last invocation repeats its last row (computed, never stored)
  [[unroll]] for (uint r = 0u; r < R; ++r) row[r] = int(min(m0 + r, p.n_out - 1u));

  vec4 acc[R * TN4];  // acc[r * TN4 + g]: row r, column group g
  [[unroll]] for (uint i = 0u; i < R * TN4; ++i) acc[i] = vec4(0.0);

  // Cin is a constant, so the channel loop unrolls and each accumulator is updated once per offset over all
  // its channels: llvmpipe makes every update of a loop-carried value a masked select and, with this many
  // accumulators, a spill store (the same sums in the same order as one update per channel).
  const int cin = int(CIN), volume = int(p.volume);
  int k = 0;  // volume >= 1; a do-while, as llvmpipe runs a `for` body once more under a dead mask
  do {
    vec4 w[CIN * TN4];  // w[c * TN4 + g] = W[k][c][columns of group g]
    [[unroll]] for (uint c = 0u; c < CIN; ++c)
      [[unroll]] for (uint g = 0u; g < TN4; ++g) w[c * TN4 + g] = row_cols(weight, k * cin + int(c), g);
    [[unroll]] for (uint r = 0u; r < R; ++r) {
      const int nb = texelFetch(nbr, row[r] * volume + k).x;
      const bool present = nb >= 0;
      const int src = max(nb, 0) * cin;
      float a[CIN];
      [[unroll]] for (uint c = 0u; c < CIN; ++c) a[c] = mix(0.0, texelFetch(feats, src + int(c)).x, present);  // mix(.., bool) selects
      [[unroll]] for (uint g = 0u; g < TN4; ++g) {
        vec4 t = acc[r * TN4 + g];
        [[unroll]] for (uint c = 0u; c < CIN; ++c) t = fma(vec4(a[c]), w[c * TN4 + g], t);
        acc[r * TN4 + g] = t;
      }
    }
  } while (++k < volume);

  load_affine();
  [[unroll]] for (uint r = 0u; r < R; ++r) {
    if (m0 + r >= p.n_out) continue;
    [[unroll]] for (uint g = 0u; g < TN4; ++g) store_out(m0 + r, n0, g, epilogue(acc[r * TN4 + g], m0 + r, g));
  }
}
