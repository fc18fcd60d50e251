#version 450
// The whole stride-2, K = 2 down-sampling in one workgroup that is one subgroup of 8 lanes (small inputs;
// src/sparse/sparse_kernel_map.cpp): parents q = c & keep, their distinct values in order of first occurrence
// (the same order as unique_coords), the output count and neighbors[o * 8 + k] = j. It gives exactly what
// the multi-dispatch path gives; it exists because a dispatch costs more on CPU drivers than the work of a
// coarse level. Lane l owns the contiguous rows [l·per, (l+1)·per), so an output index is the
// first rows of the lanes before its first row's lane plus that lane's own before it: three passes over
// the rows (insert, read back, write) and three barriers, subgroup barriers (with workgroup barriers
// llvmpipe runs a kernel as a coroutine, which is slower).
// The table is left as a hash of the output coordinates: each parent's slot ends up holding its output row
// (the last pass), so the coarse level's maps need not hash it again (CoordHash over out_coords, same hash
// function and probing; the capacity, >= 2n, exceeds twice the output count).
// Only CPU drivers take it (the host checks), and there the buffers are plain host memory, so a lane's
// stores before a barrier are seen by the other lanes after it without `coherent`, which llvmpipe turns into
// far costlier accesses (with it, 1.5-2x the kernel's time on the 392- and 1,305-row levels).
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
layout(local_size_x_id = 0) in;
#define ESAM_HASH_NO_FIND
#include "sparse_hash.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;                          // RGBA32I [n], fine coordinates
layout(std430, binding = 1) buffer Table { uint table[]; };  // [capacity], filled EMPTY: input rows, then output rows
layout(std430, binding = 2) buffer Rep { int rep[]; };    // [n] scratch: the parent's slot, then its first row
layout(std430, binding = 3) buffer Rank { int rank[]; };  // [n] scratch: (first rows before it in its lane) << 16 | slot
layout(std430, binding = 4) writeonly buffer OutCoords { ivec4 out_coords[]; };  // [n] (first count rows)
layout(std430, binding = 5) buffer Neighbors { int neighbors[]; };      // [n, 8], filled with -1
layout(std430, binding = 6) writeonly buffer Count { uint count[]; };            // [1]
layout(std430, binding = 7) writeonly buffer OverBudget { uint over_budget[]; };  // [1]: 1 = redo on the parallel path
// The table's and the neighbours' memory again, for the clears: one 16-byte store per lane costs about what a
// 4-byte one does there.
layout(std430, binding = 8) writeonly buffer Table4 { uvec4 table4[]; };
layout(std430, binding = 9) writeonly buffer Neighbors4 { ivec4 neighbors4[]; };

layout(push_constant) uniform Push {
  uint n;
  int keep;   // ~(2s - 1)
  int log2s;
  uint mask;  // table capacity - 1 (capacity >= 2n, a power of two)
} p;

shared uint lane_firsts[gl_WorkGroupSize.x];
shared uint any_over;

// CPU drivers end an invocation's loops after a fixed number of iterations in all (DeviceCaps::max_loop_iterations),
// and an invocation there is one SIMD vector of the 8 lanes: a probe loop runs as long as its longest lane, so
// the vector's probe iterations are bounded only by the sum of its lanes' probes. The row loops are bounded by
// the host's row limit (at most ~8,200 iterations with the probe loops' extra checks, ~2,300 more for the
// clears); the probes are not (a pathological clustering could make them long), so each lane stops at this
// budget (8 x 6,800 + 10,500 stays inside the limit, checked on the host) and the host redoes the map on the
// parallel path.
layout(constant_id = 1) const uint PROBE_BUDGET = 6800u;
// Whether the kernel clears the table and the neighbours itself (small inputs) or finds them filled by the
// host: a fill is a memset on the queue's thread, and the kernel then runs on a pool thread, often on the
// other core, where every line of the fill it touches is a cross-core miss. Above a few thousand rows the
// clears cost more than the misses.
layout(constant_id = 2) const bool CLEARS = true;
uint probes_spent = 0u;
bool over = false;

ivec3 parent_of(int j) { return texelFetch(Coords, j).xyz & p.keep; }

void sync() {
  subgroupMemoryBarrierBuffer();
  subgroupMemoryBarrierShared();
  subgroupBarrier();
}

void main() {
  const uint lane = gl_LocalInvocationID.x, lanes = gl_WorkGroupSize.x;
  const uint per = (p.n + lanes - 1u) / lanes;
  const uint begin = min(p.n, lane * per), end = min(p.n, begin + per);

  if (lane == 0u) any_over = 0u;
  if (CLEARS) {  // the empty table (capacity >= 16, a power of two)
    for (uint w = lane * 4u; w <= p.mask / 4u; w += lanes * 4u) {
      [[unroll]] for (uint u = 0u; u < 4u; ++u) table4[w + u] = uvec4(ESAM_HASH_EMPTY);
    }
  }
  sync();

  // Insert: each parent's slot ends up holding its smallest input row, whatever the order of the lanes; each
  // row keeps the slot (where its parent is) for the read-back.
  for (uint j = begin; j < end; ++j) {
    const ivec3 q = parent_of(int(j));
    uint s = esam_coord_hash(q) & p.mask;
    for (uint probe = 0u; probe <= p.mask && !over; ++probe) {
      if (++probes_spent > PROBE_BUDGET) over = true;
      // A plain read first: a slot only ever goes from empty to a row of its parent and then to smaller rows
      // of it, so a stale read still names the slot's parent, and a row not below it needs no atomic (most
      // rows: their parent is there already, from an earlier row of this lane or of a lane before).
      uint old = table[s];
      if (old == ESAM_HASH_EMPTY) {
        old = atomicCompSwap(table[s], ESAM_HASH_EMPTY, j);
        if (old == ESAM_HASH_EMPTY) break;
      }
      if (parent_of(int(old)) == q) {
        if (j < old) atomicMin(table[s], j);
        break;
      }
      s = (s + 1u) & p.mask;
    }
    rep[j] = int(s);
  }
  sync();

  // Read back: the parent's first row, and for first rows their rank in the lane and their slot (stored for
  // every row, read only for first rows: an unconditional store; slots < 2^15, ranks < 2^11).
  uint firsts = 0u;
  for (uint j = begin; j < end; ++j) {
    const uint s = uint(rep[j]);
    const int r = int(table[s]);
    rep[j] = r;
    rank[j] = int((firsts << 16u) | s);
    firsts += r == int(j) ? 1u : 0u;
  }
  lane_firsts[lane] = firsts;
  if (over) atomicOr(any_over, 1u);
  sync();
  if (any_over != 0u) {  // every lane takes this branch (after the barrier), so no barrier is skipped unevenly
    if (lane == 0u) over_budget[0] = 1u;
    return;
  }
  uint counts[gl_WorkGroupSize.x];  // first rows per lane
  uint total = 0u;
  [[unroll]] for (uint l = 0u; l < lanes; ++l) {
    counts[l] = lane_firsts[l];
    total += counts[l];
  }
  if (lane == 0u) {
    over_budget[0] = 0u;
    count[0] = total;
  }
  if (CLEARS) {  // the outputs' absent neighbours
    for (uint o = lane; o < total; o += lanes) {
      neighbors4[2u * o] = ivec4(-1);
      neighbors4[2u * o + 1u] = ivec4(-1);
    }
    sync();
  }

  // Write: output index of row j's parent = first rows in the lanes before its first row's lane + that row's
  // rank in its lane; first rows also write the output coordinate and turn their slot into the output row.
  for (uint j = begin; j < end; ++j) {
    const int r = rep[j];
    const uint packed = uint(rank[r]);
    uint v = packed >> 16u;
    [[unroll]] for (uint l = 0u; l + 1u < lanes; ++l) v += uint(r) >= (l + 1u) * per ? counts[l] : 0u;
    const ivec3 c = texelFetch(Coords, int(j)).xyz;
    const ivec3 i = ((c - (c & p.keep)) >> p.log2s) & 1;
    neighbors[v * 8u + uint(i.x + 2 * i.y + 4 * i.z)] = int(j);
    if (r == int(j)) {
      out_coords[v] = ivec4(c & p.keep, 0);
      table[packed & 0xFFFFu] = v;
    }
  }
}
