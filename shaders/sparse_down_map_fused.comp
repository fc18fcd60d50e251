#version 450
// The whole stride-2, K = 2 down-sampling in one workgroup (small inputs; src/ops/sparse_kernel_map.cpp):
// parents q = c & keep, their distinct values in order of first occurrence (the same order as
// unique_coords), parent[j], the output count and neighbors[o * 8 + k] = j. It gives exactly what the
// multi-dispatch path gives; it exists because a dispatch costs ~0.1 ms on CPU drivers, which is more than
// the work of a coarse level. Lane l owns the contiguous rows [l·per, (l+1)·per), so the ranks come from
// one exclusive sum of per-lane counts and the whole kernel needs four barriers.
// The table is left as a hash of the output coordinates: each parent's slot ends up holding its output row
// (phase 3), so the coarse level's maps need not hash it again (CoordHash over out_coords, same hash function
// and probing; the capacity, >= 2n, exceeds twice the output count).
// Only CPU drivers take it (the host checks), and there the buffers are plain host memory, so a lane's
// stores before a barrier are seen by the other lanes after it without `coherent`, which llvmpipe turns into
// far costlier accesses (with it, 1.5-2x the kernel's time on the 392- and 1,305-row levels). The empty table
// and the absent neighbours come from fills before the dispatch.
#extension GL_EXT_control_flow_attributes : require
layout(local_size_x_id = 0) in;
#define ESAM_HASH_NO_FIND
#include "sparse_hash.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;                          // RGBA32I [n], fine coordinates
layout(std430, binding = 1) buffer Table { uint table[]; };  // [capacity], filled EMPTY: input rows, then output rows
layout(std430, binding = 2) buffer Rep { int rep[]; };             // [n] scratch: first row of the parent
layout(std430, binding = 3) buffer Rank { int rank[]; };           // [n] scratch: slot, then output, of a first row
layout(std430, binding = 4) writeonly buffer OutCoords { ivec4 out_coords[]; };  // [n] (first count rows)
layout(std430, binding = 5) writeonly buffer Parent { int parent[]; };           // [n]
layout(std430, binding = 6) buffer Neighbors { int neighbors[]; };      // [n, 8], filled with -1
layout(std430, binding = 7) writeonly buffer Count { uint count[]; };            // [1]
layout(std430, binding = 8) writeonly buffer OverBudget { uint over_budget[]; };  // [1]: 1 = redo on the parallel path

layout(push_constant) uniform Push {
  uint n;
  int keep;   // ~(2s - 1)
  int log2s;
  uint mask;  // table capacity - 1 (capacity >= 2n, a power of two)
} p;

shared uint lane_firsts[gl_WorkGroupSize.x];
shared uint any_over;

// llvmpipe silently ends an invocation's loops after 65535 iterations in all (src/ops/sparse_conv.cpp). The
// row loops are bounded by the host's row limit; the hash probes are not (a pathological clustering could
// make them long), so they stop at this budget per lane and the host redoes the map on the parallel path.
layout(constant_id = 1) const uint PROBE_BUDGET = 30000u;
uint probes_spent = 0u;
bool over = false;

ivec3 parent_of(int j) { return texelFetch(Coords, j).xyz & p.keep; }

void sync() {
  memoryBarrierBuffer();
  memoryBarrierShared();
  barrier();
}

void main() {
  const uint lane = gl_LocalInvocationID.x, lanes = gl_WorkGroupSize.x;
  const uint per = (p.n + lanes - 1u) / lanes;
  const uint begin = min(p.n, lane * per), end = min(p.n, begin + per);

  if (lane == 0u) any_over = 0u;
  sync();

  // Each parent's slot ends up holding its smallest input row, whatever the order of the lanes.
  for (uint j = begin; j < end; ++j) {
    const ivec3 q = parent_of(int(j));
    uint s = esam_coord_hash(q) & p.mask;
    for (uint probe = 0u; probe <= p.mask && !over; ++probe) {
      if (++probes_spent > PROBE_BUDGET) over = true;
      const uint old = atomicCompSwap(table[s], ESAM_HASH_EMPTY, j);
      if (old == ESAM_HASH_EMPTY) break;
      if (parent_of(int(old)) == q) {
        atomicMin(table[s], j);
        break;
      }
      s = (s + 1u) & p.mask;
    }
  }
  sync();

  uint firsts = 0u;
  for (uint j = begin; j < end; ++j) {
    const ivec3 q = parent_of(int(j));
    uint s = esam_coord_hash(q) & p.mask;
    int r = -1;
    for (uint probe = 0u; probe <= p.mask && !over; ++probe) {
      if (++probes_spent > PROBE_BUDGET) over = true;
      const uint t = table[s];
      if (t == ESAM_HASH_EMPTY) break;  // not reached: q was inserted above
      if (parent_of(int(t)) == q) {
        r = int(t);
        break;
      }
      s = (s + 1u) & p.mask;
    }
    rep[j] = r;
    if (r == int(j)) {
      rank[j] = int(s);  // the parent's slot, for phase 3
      ++firsts;
    }
  }
  lane_firsts[lane] = firsts;
  if (over) atomicOr(any_over, 1u);
  sync();
  if (any_over != 0u) {  // every lane takes this branch (after the barrier), so no barrier is skipped unevenly
    if (lane == 0u) over_budget[0] = 1u;
    return;
  }
  if (lane == 0u) over_budget[0] = 0u;

  // Output index of a first row = first rows before it: the lanes before this one, then this lane's own.
  uint o = 0u;
  for (uint l = 0u; l < lane; ++l) o += lane_firsts[l];
  for (uint j = begin; j < end; ++j) {
    if (rep[j] != int(j)) continue;
    table[uint(rank[j])] = o;
    rank[j] = int(o);
    out_coords[o] = ivec4(parent_of(int(j)), 0);
    ++o;
  }
  if (lane == lanes - 1u) count[0] = o;
  sync();

  for (uint j = begin; j < end; ++j) {
    const int v = rank[rep[j]];
    parent[j] = v;
    const ivec3 c = texelFetch(Coords, int(j)).xyz;
    const ivec3 i = ((c - (c & p.keep)) >> p.log2s) & 1;
    neighbors[v * 8 + i.x + 2 * i.y + 4 * i.z] = int(j);
  }
}
