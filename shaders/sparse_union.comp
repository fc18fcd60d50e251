#version 450
// Union of two coordinate sets A, B with C channels each. Output order: A's rows in A's order, then the
// rows of B whose coordinate is not in A, in B's order (newb = their compacted indices, count of them
// in count[0]). Where both exist the features combine (ADD: a + b, else max(a, b)); where one side is
// missing the other is copied (max of one value, or + 0). One element per invocation over the upper
// bound (nA + nB) · C; rows beyond nA + count are skipped. See src/sparse/sparse_ops.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "fast_div.glsl"
#include "flat_grid.glsl"

layout(constant_id = 1) const bool ADD = false;

layout(binding = 0) uniform isamplerBuffer CoordsA;  // RGBA32I [nA]
layout(binding = 1) uniform isamplerBuffer CoordsB;  // RGBA32I [nB]
layout(binding = 2) uniform samplerBuffer FeatsA;    // R32F [nA * C]
layout(binding = 3) uniform samplerBuffer FeatsB;    // R32F [nB * C]
layout(binding = 4) uniform isamplerBuffer InB;      // R32I [nA]: row of B at A's coordinate, or -1
layout(binding = 5) uniform usamplerBuffer NewB;     // R32UI [nB]
layout(binding = 6) uniform usamplerBuffer Count;    // R32UI [1]
layout(std430, binding = 7) writeonly buffer OutCoords { ivec4 out_coords[]; };
layout(std430, binding = 8) writeonly buffer OutFeats { float out_feats[]; };

layout(push_constant) uniform Push {
  uint total;  // (nA + nB) * C
  uint C, c_magic, c_shift;
  uint nA;
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint r = esam_fast_div(e, p.c_magic, p.c_shift), c = e - r * p.C;
  if (r < p.nA) {
    const int j = texelFetch(InB, int(r)).x;
    const float a = texelFetch(FeatsA, int(e)).x;
    float v = a;
    if (j >= 0) {
      const float b = texelFetch(FeatsB, int(uint(j) * p.C + c)).x;
      v = ADD ? a + b : max(a, b);
    }
    out_feats[e] = v;
    if (c == 0u) out_coords[r] = texelFetch(CoordsA, int(r));
    return;
  }
  const uint t = r - p.nA;
  if (t >= texelFetch(Count, 0).x) return;
  const uint j = texelFetch(NewB, int(t)).x;
  out_feats[e] = texelFetch(FeatsB, int(j * p.C + c)).x;
  if (c == 0u) out_coords[r] = texelFetch(CoordsB, int(j));
}
