#version 450
// Kernel-offset lookups: for query row o and kernel index k (x fastest: i = (k % K, k / K % K, k / K²)),
// out[o * vol + k] = row of Keys at Queries[o] + (i - centre) * step, or -1. With vol = 1 this is a
// plain lookup; WRITE_FLAGS also writes flags[e] = (out[e] == e) ("row e is its coordinate's
// representative", used when the queries are the keys themselves), or with MISS_FLAGS flags[e] =
// (out[e] < 0). See src/ops/sparse_hash.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 1) const bool WRITE_FLAGS = false;
layout(constant_id = 2) const bool MISS_FLAGS = false;
// Kernel size as a constant: the divisions by K and K³ below then compile to multiplies (llvmpipe runs a
// variable integer division lane by lane, which made them most of this kernel's time).
layout(constant_id = 3) const uint K = 3;
const uint VOL = K * K * K;
const int CENTRE = int(K % 2u == 1u ? K / 2u : 0u);

layout(binding = 0) uniform isamplerBuffer Keys;     // RGBA32I, the table's key rows
layout(binding = 1) uniform usamplerBuffer Table;    // R32UI [capacity]
layout(binding = 2) uniform isamplerBuffer Queries;  // RGBA32I [nq]
layout(std430, binding = 3) writeonly buffer Out { int rows[]; };
layout(std430, binding = 4) writeonly buffer Flags { uint flags[]; };

#include "sparse_hash.glsl"

layout(push_constant) uniform Push {
  uint total;  // nq * K³
  int step;    // dilation * tensor stride
  uint mask;   // capacity - 1
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.total) return;
  const uint o = e / VOL, k = e - o * VOL;
  const ivec3 i = ivec3(int(k % K), int((k / K) % K), int(k / (K * K)));
  const ivec3 c = texelFetch(Queries, int(o)).xyz + (i - CENTRE) * p.step;
  const int r = esam_hash_find(c, p.mask);
  rows[e] = r;
  if (WRITE_FLAGS) flags[e] = (MISS_FLAGS ? r < 0 : r == int(e)) ? 1u : 0u;
}
