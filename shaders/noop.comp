#version 450
// The smallest useful kernel, for measuring the cost of one dispatch.
layout(local_size_x = 64) in;
layout(std430, binding = 0) buffer Out { uint v[]; };
void main() {
  if (gl_GlobalInvocationID.x == 0u) v[0] += 1u;
}
