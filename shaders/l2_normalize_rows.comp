#version 450
// Row-wise L2 normalisation as torch.nn.functional.normalize: out = x / max(‖x‖₂, eps). One invocation per
// row; the squared norm is summed in ascending column order.
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer X;  // [R, C]
layout(std430, binding = 1) writeonly buffer Out { float o[]; };  // [R, C]

layout(push_constant) uniform Push { uint R, C; float eps; } p;

void main() {
  const uint r = esam_flat_invocation();
  if (r >= p.R) return;
  const uint base = r * p.C;
  float ss = 0.0;
  for (uint c = 0u; c < p.C; ++c) {
    const float v = texelFetch(X, int(base + c)).x;
    ss = fma(v, v, ss);
  }
  const float d = max(sqrt(ss), p.eps);
  for (uint c = 0u; c < p.C; ++c) o[base + c] = texelFetch(X, int(base + c)).x / d;
}
