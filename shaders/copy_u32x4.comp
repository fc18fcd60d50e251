#version 450
// Bandwidth probe and bulk copy: 4 RGBA32UI texels per invocation, read through a texel buffer (the
// fast read path on lavapipe) and written as uvec4 to a storage buffer.
layout(local_size_x_id = 0) in;
layout(binding = 0) uniform usamplerBuffer src;
layout(std430, binding = 1) writeonly buffer Dst { uvec4 dst[]; };
layout(push_constant) uniform Push { uint n4; } p;  // number of 16-byte texels

void main() {
  const uint base = gl_GlobalInvocationID.x * 4u;
  for (uint i = 0u; i < 4u; ++i)
    if (base + i < p.n4) dst[base + i] = texelFetch(src, int(base + i));
}
