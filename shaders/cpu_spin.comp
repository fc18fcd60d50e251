#version 450
// Busy work for finding a CPU driver's compute threads (src/gpu/cpu_driver_threads.cpp): each invocation runs
// two dependent FMA chains for `iterations` steps and stores the result, so the work cannot be dropped.
layout(local_size_x = 8) in;
layout(std430, binding = 0) writeonly buffer Out { float v[]; };
layout(push_constant) uniform Push { uint iterations; } p;
void main() {
  float a = float(gl_GlobalInvocationID.x) * 1e-3, b = 1.0;
  for (uint i = 0u; i < p.iterations; ++i) {
    a = fma(a, 0.999, b * 1e-3);
    b = fma(b, 0.999, a * 1e-3);
    a = fma(a, 0.999, b * 1e-3);
    b = fma(b, 0.999, a * 1e-3);
  }
  v[gl_GlobalInvocationID.x] = a + b;
}
