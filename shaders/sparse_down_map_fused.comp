#version 450
// The whole stride-2, K = 2 down-sampling in one workgroup that is one subgroup (small inputs, CPU drivers;
// src/ops/sparse_kernel_map.cpp): parents q = c & keep, their distinct values in order of first occurrence
// (the same order as unique_coords), the output count and neighbors[o * 8 + k] = j. It gives exactly what
// the multi-dispatch path gives; it exists because a dispatch costs ~25 us on CPU drivers, more than the
// work of a coarse level.
// The lanes take the rows in steps of W consecutive rows (row j = step · W + lane), three passes:
//  1. insert: each row's parent goes into the table with the row (tagged), or finds it there;
//  2. rank: a row whose parent's slot still holds the row itself is its parent's first; the step's first
//     rows take the next output indices in row order (a subgroup prefix sum) and put them in their slots,
//     so the table ends as a hash of the output coordinates (CoordHash over out_coords, same hash function
//     and probing; the capacity, >= 2n, exceeds twice the output count) and the coarse level's maps need
//     not hash it again;
//  3. write: every row scatters itself into its parent's neighbours.
// Order: a parent's first row must win its slot. llvmpipe runs a storage access of the subgroup lane by
// lane in lane order and the steps in row order, so the smallest row of a parent always meets the slot
// first (rows of one parent walk the same probe sequence) and no atomicMin is needed. That is llvmpipe's
// behaviour, not Vulkan's promise, so the insert checks it: a row that finds its parent held by a later row
// flags the map, and the host redoes it on the parallel path (REVERSE_LANES makes the tests see that).
// Only CPU drivers take it (the host checks), and there the buffers are plain host memory, so a lane's
// stores before a barrier are seen by the other lanes after it without `coherent`, which llvmpipe turns into
// far costlier accesses (with it, 1.5-2x the kernel's time on the 392- and 1,305-row levels). Barriers are
// subgroup barriers: with workgroup barriers llvmpipe runs the kernel as a coroutine, ~10 % slower.
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require
#extension GL_KHR_shader_subgroup_arithmetic : require
layout(local_size_x_id = 0) in;  // W = the subgroup size
#define ESAM_HASH_NO_FIND
#include "sparse_hash.glsl"

layout(binding = 0) uniform isamplerBuffer Coords;                          // RGBA32I [n], fine coordinates
// [capacity + 1] (the last word a spare): rows | TAG while building, then output rows; EMPTY elsewhere
layout(std430, binding = 1) buffer Table { uint table[]; };
layout(std430, binding = 2) buffer Slot { uint slot_of[]; };                      // [n] scratch: the row's slot
layout(std430, binding = 3) writeonly buffer OutCoords { ivec4 out_coords[]; };  // [n] (first count rows)
layout(std430, binding = 4) buffer Neighbors { int neighbors[]; };      // [n, 8]
layout(std430, binding = 5) writeonly buffer Count { uint count[]; };            // [1]
layout(std430, binding = 6) writeonly buffer OverBudget { uint over_budget[]; };  // [1]: 1 = redo on the parallel path
// The table's and the neighbours' memory again, for the clears: one 16-byte store per lane costs about what a
// 4-byte one does there.
layout(std430, binding = 7) writeonly buffer Table4 { uvec4 table4[]; };
layout(std430, binding = 8) writeonly buffer Neighbors4 { ivec4 neighbors4[]; };

layout(push_constant) uniform Push {
  uint n;
  int keep;   // ~(2s - 1)
  int log2s;
  uint mask;  // table capacity - 1 (capacity >= 2n, a power of two)
} p;

// llvmpipe silently ends an invocation's loops after 65535 iterations in all (src/ops/sparse_conv.cpp), and
// an invocation there is one SIMD vector of the 8 lanes: a probe loop runs as long as its longest lane, so
// the vector's probe iterations are bounded only by the sum of its lanes' probes. The step loops are bounded
// by the host's row limit (3 x 2,049 iterations, ~2,300 more for the clears); the probes are not (a
// pathological clustering could make them long), so each lane stops at this budget (8 x 6,800 + 8,500 stays
// inside the limit) and the host redoes the map on the parallel path.
layout(constant_id = 1) const uint PROBE_BUDGET = 6800u;
// Whether the kernel clears the table and the neighbours itself (small inputs) or finds them filled by the
// host: a fill is a memset on the queue's thread, and the kernel then runs on a pool thread, often on the
// other core, where every line of the fill it touches is a cross-core miss (bimodal: about half the runs of
// the 1,305-row level took 85 us instead of 60 with the fill, against a steady 60 with the clears). Above a
// few thousand rows the clears cost more than the misses.
layout(constant_id = 2) const bool CLEARS = true;
// Tests only: the lanes take a step's rows in reverse, so later rows meet their parent's slot first.
layout(constant_id = 3) const bool REVERSE_LANES = false;

const uint TAG = 0x80000000u;  // marks a table entry that is still an input row (EMPTY has it too)

shared uint flagged;

void sync() {
  subgroupMemoryBarrierBuffer();
  subgroupMemoryBarrierShared();
  subgroupBarrier();
}

ivec3 parent_of(uint j) { return texelFetch(Coords, int(j)).xyz & p.keep; }

// llvmpipe gives a value computed inside a loop and used after it the value of the vector's last iteration
// (later iterations of other lanes overwrite it under a dead mask: a load there reads 0), so every value used
// after a loop here is one the loop carries from iteration to iteration, updated after its exits.
void main() {
  const uint lane = gl_LocalInvocationID.x, W = gl_WorkGroupSize.x;
  const uint steps = (p.n + W - 1u) / W;
  const uint row_lane = REVERSE_LANES ? W - 1u - lane : lane;
  if (lane == 0u) flagged = gl_SubgroupSize == W ? 0u : 1u;  // the barriers below need one subgroup
  if (CLEARS) {  // the empty table (capacity >= 16, a power of two; the spare word need not be cleared)
    for (uint w = lane * 4u; w <= p.mask / 4u; w += W * 4u) {
      [[unroll]] for (uint u = 0u; u < 4u; ++u) table4[w + u] = uvec4(ESAM_HASH_EMPTY);
    }
  }
  sync();

  // Insert. A row that finds its parent's slot held by a later row is out of order (see the top).
  bool bad = false;
  uint probes_spent = 0u;
  for (uint i = 0u; i < steps; ++i) {
    const uint j = i * W + row_lane;
    if (j < p.n) {
      const ivec3 q = parent_of(j);
      uint s = esam_coord_hash(q) & p.mask;
      uint old = atomicCompSwap(table[s], ESAM_HASH_EMPTY, j | TAG);
      for (;;) {
        if (old == ESAM_HASH_EMPTY || parent_of(old & ~TAG) == q) break;
        if (++probes_spent > PROBE_BUDGET) break;
        s = (s + 1u) & p.mask;
        old = atomicCompSwap(table[s], ESAM_HASH_EMPTY, j | TAG);
      }
      bad = bad || (old != ESAM_HASH_EMPTY && (old & ~TAG) > j);
      slot_of[j] = s;
    }
  }
  if (bad || probes_spent > PROBE_BUDGET) atomicOr(flagged, 1u);
  sync();
  if (flagged != 0u) {  // every lane takes this branch (after the barrier), so no barrier is skipped unevenly
    if (lane == 0u) over_budget[0] = 1u;
    return;
  }

  // Rank: first rows in row order (a step's rows are consecutive, lane order = row order) take the next
  // output indices and store them in their slots; other rows store to the spare word (an unconditional
  // store: llvmpipe's masked stores are per-lane branches). A slot already holding an output row (untagged)
  // belongs to a parent whose first row came in an earlier step.
  uint total = 0u;  // first rows of the steps before (the same in all lanes)
  for (uint i = 0u; i < steps; ++i) {
    const uint j = i * W + lane;
    const uint jc = min(j, p.n - 1u);
    const uint s = slot_of[jc];
    const bool first = j < p.n && table[s] == (j | TAG);
    const uint v = total + subgroupExclusiveAdd(first ? 1u : 0u);
    table[first ? s : p.mask + 1u] = v;
    if (first) out_coords[v] = ivec4(parent_of(j), 0);
    total += subgroupAdd(first ? 1u : 0u);
  }
  if (lane == 0u) {
    over_budget[0] = 0u;
    count[0] = total;
  }
  if (CLEARS) {  // the outputs' absent neighbours
    for (uint o = lane; o < total; o += W) {
      neighbors4[2u * o] = ivec4(-1);
      neighbors4[2u * o + 1u] = ivec4(-1);
    }
  }
  sync();

  // Write: each row into its parent's row of the map, at its offset k = i_x + 2 i_y + 4 i_z.
  for (uint i = 0u; i < steps; ++i) {
    const uint j = i * W + lane;
    if (j < p.n) {
      const uint v = table[slot_of[j]];
      const ivec3 c = texelFetch(Coords, int(j)).xyz;
      const ivec3 k = ((c - (c & p.keep)) >> p.log2s) & 1;
      neighbors[v * 8u + uint(k.x + 2 * k.y + 4 * k.z)] = int(j);
    }
  }
}
