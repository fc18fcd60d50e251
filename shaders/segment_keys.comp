#version 450
// Segment reduction, step 1: sort keys from segment ids. key = min(id, S), read as unsigned, so that
// ids outside [0, S) (negative i32 ones included) all become S, sort after every real segment and are
// never reduced. Four ids per invocation. See src/ops/segment.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform usamplerBuffer ids;  // RGBA32UI view over n ids (i32 or u32 bits)
layout(std430, binding = 1) writeonly buffer Keys { uvec4 keys4[]; };

layout(push_constant) uniform Push {
  uint n;
  uint segments;
} p;

void main() {
  const uint t = esam_flat_invocation();
  const uint e = t * 4u;
  if (e >= p.n) return;
  const uvec4 k = min(texelFetch(ids, int(t)), uvec4(p.segments));
  if (e + 4u <= p.n) {
    keys4[t] = k;
  } else {  // the last, partial vector
    for (uint c = 0u; e + c < p.n; ++c) keys4[t][c] = k[c];
  }
}
