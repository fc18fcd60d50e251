#version 450
// Rearranges a ConvTranspose2d weight [Cin, Cout, 2, 2] into two GEMM operands, one per output row
// parity dy: packed[dy][dx·Cout + co][ci] = w[ci][co][dy][dx], so that the GEMM of one dy writes the
// 2·Cout contiguous outputs (2x, dx = 0..1, all channels) of an input pixel. The bias [Cout] is repeated
// for both dx: packed_bias[dx·Cout + co] = bias[co].
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(constant_id = 1) const bool HAS_BIAS = false;

layout(binding = 0) uniform samplerBuffer Wt;
layout(binding = 1) uniform samplerBuffer Bias;
layout(std430, binding = 2) writeonly buffer Packed { float packed_w[]; };
layout(std430, binding = 3) writeonly buffer PackedBias { float packed_bias[]; };

layout(push_constant) uniform Push {
  uint weights, Cin, Cout;  // weights = 4·Cout·Cin
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e < p.weights) {
    const uint r = e / p.Cin, ci = e - r * p.Cin;  // r = dy·2Cout + dx·Cout + co
    const uint dy = r / (2u * p.Cout), n = r - dy * 2u * p.Cout;
    const uint dx = n / p.Cout, co = n - dx * p.Cout;
    packed_w[e] = texelFetch(Wt, int(((ci * p.Cout + co) * 2u + dy) * 2u + dx)).x;
  } else if (HAS_BIAS && e < p.weights + 2u * p.Cout) {
    const uint n = e - p.weights;
    packed_bias[n] = texelFetch(Bias, int(n % p.Cout)).x;
  }
}
