#version 450
// Coordinate lookups: out[e] = row of Keys at Queries[e], or -1. WRITE_FLAGS also writes flags[e] =
// (out[e] == e) ("row e is its coordinate's representative", used when the queries are the keys
// themselves), or with MISS_FLAGS flags[e] = (out[e] < 0). See src/sparse/sparse_hash.cpp. (Submanifold
// kernel maps have their own kernel, sparse_submanifold_query.comp.)
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 1) const bool WRITE_FLAGS = false;
layout(constant_id = 2) const bool MISS_FLAGS = false;

layout(binding = 0) uniform isamplerBuffer Keys;     // RGBA32I, the table's key rows
layout(binding = 1) uniform usamplerBuffer Table;    // R32UI [capacity]
layout(binding = 2) uniform isamplerBuffer Queries;  // RGBA32I [nq]
layout(std430, binding = 3) writeonly buffer Out { int rows[]; };
layout(std430, binding = 4) writeonly buffer Flags { uint flags[]; };

#include "sparse_hash.glsl"

layout(push_constant) uniform Push {
  uint n;     // queries
  uint mask;  // capacity - 1
} p;

void main() {
  const uint e = esam_flat_invocation();
  if (e >= p.n) return;
  const int r = esam_hash_find(texelFetch(Queries, int(e)).xyz, p.mask);
  rows[e] = r;
  if (WRITE_FLAGS) flags[e] = (MISS_FLAGS ? r < 0 : r == int(e)) ? 1u : 0u;
}
