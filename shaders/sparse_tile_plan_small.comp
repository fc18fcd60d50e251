#version 450
// Tile plan of a small kernel map in one workgroup that is one subgroup (CPU drivers: one dispatch instead
// of the ~10 of the key kernel plus a radix argsort): the keys of sparse_tile_key.glsl, counted in shared
// memory, an exclusive scan of the counts, then a stable counting sort that places W entries per step
// (an entry's rank among the step's entries with the same key comes from subgroup shuffles), so the order is
// exactly the argsort's (by key, then by entry). Subgroup barriers only: with workgroup barriers lavapipe runs
// the kernel as a coroutine, which is much slower.
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_shuffle : require
layout(local_size_x_id = 0) in;                  // W = the subgroup size (8 on lavapipe)
layout(constant_id = 1) const uint BINS = 1536;  // parts << part_volume

layout(binding = 0) uniform isamplerBuffer nbr;  // i32 [n_out, volume]
layout(std430, binding = 1) buffer Keys { uint keys[]; };              // scratch [parts · n_out]
layout(std430, binding = 2) writeonly buffer Order { uint order[]; };  // [parts · n_out]

layout(push_constant) uniform Push {
  uint n_out, volume, part_volume, parts;
} p;

#include "sparse_tile_key.glsl"

shared uint start[BINS];
shared uint lane_sums[gl_WorkGroupSize.x];

void main() {
  const uint lid = gl_LocalInvocationID.x, W = gl_WorkGroupSize.x;
  for (uint b = lid; b < BINS; b += W) start[b] = 0u;
  subgroupMemoryBarrierShared();
  subgroupBarrier();
  const uint total = p.n_out * p.parts;
  for (uint id = lid; id < total; id += W) {
    const uint key = tile_key(id);
    keys[id] = key;
    atomicAdd(start[key], 1u);
  }
  subgroupMemoryBarrierBuffer();
  subgroupMemoryBarrierShared();
  subgroupBarrier();

  // Exclusive scan of the counts: each lane sums a segment, then rewrites it as offsets.
  const uint seg = (BINS + W - 1u) / W, b0 = min(lid * seg, BINS), b1 = min(b0 + seg, BINS);
  uint sum = 0u;
  for (uint b = b0; b < b1; ++b) sum += start[b];
  lane_sums[lid] = sum;
  subgroupMemoryBarrierShared();
  subgroupBarrier();
  uint before = 0u;
  for (uint l = 0u; l < lid; ++l) before += lane_sums[l];
  for (uint b = b0; b < b1; ++b) {
    const uint c = start[b];
    start[b] = before;
    before += c;
  }
  subgroupMemoryBarrierShared();
  subgroupBarrier();

  // Stable placement, W entries per step: rank = earlier entries of the step with the same key.
  for (uint id0 = 0u; id0 < total; id0 += W) {
    const uint id = id0 + lid;
    const uint key = id < total ? keys[id] : 0xFFFFFFFFu;
    uint rank = 0u, same = 0u;
    for (uint l = 0u; l < W; ++l) {
      const uint other = subgroupShuffle(key, l);
      rank += other == key && l < lid ? 1u : 0u;
      same += other == key ? 1u : 0u;
    }
    const uint base = id < total ? start[key] : 0u;
    subgroupBarrier();
    if (id < total) {
      order[base + rank] = id;
      if (rank == 0u) start[key] = base + same;  // one writer per key
    }
    subgroupMemoryBarrierShared();
    subgroupBarrier();
  }
}
