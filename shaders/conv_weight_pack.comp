#version 450
// Rearranges a conv2d weight [Cout, Cin, kh, kw] into the GEMM operand [Cout, Kp] whose columns follow the
// im2col order of im2col_nhwc.comp, k = (ky·kw + kx)·Cin + ci, with zeros in the columns K..Kp−1.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Wt;
layout(std430, binding = 1) writeonly buffer Packed { float packed_w[]; };

layout(push_constant) uniform Push {
  uint total, Cin, taps, K, Kp;  // taps = kh·kw, K = Cin·taps
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint n = e / p.Kp, k = e - n * p.Kp;
  float w = 0.0;
  if (k < p.K) {
    const uint tap = k / p.Cin, ci = k - tap * p.Cin;
    w = texelFetch(Wt, int(n * p.K + ci * p.taps + tap)).x;
  }
  packed_w[e] = w;
}
