#version 450
// Output-stationary sparse convolution (MinkowskiEngine semantics, docs/inference.md §3.2):
//   out[o] = relu?( (Σ_k in[nbr[o][k]] · W[k]) · scale + shift + residual[o] ),  k ascending, absent pairs skipped.
// in [n_in, Cin], W [K³, Cin, Cout] (row vector times matrix), out [n_out, Cout]; f32.
// An invocation owns a pool of P output rows × 4·TN4 columns and is the only one to touch them, so the sum
// is deterministic without atomics. For each k it walks that k's present pairs (from sparse_conv_pairs) in
// groups of S slots, the rest in groups of R: the input rows of a group share each weight fetch, their
// partial sums (slots × 4·TN4) stay in vec4 registers over the whole Cin loop and are then added to the
// output rows (ascending k, so the order is fixed, whatever the group sizes). The x lanes
// of a workgroup span Cout and share the rows, so all their loops are uniform. Inputs, weights and pairs are
// read through texel buffers (RGBA32F where the channel count allows; lavapipe.md §4b).
#extension GL_EXT_control_flow_attributes : require
#extension GL_KHR_shader_subgroup_basic : require

layout(local_size_x_id = 0, local_size_y_id = 1) in;  // x: lanes along Cout; y: row pools (1 on lavapipe)
layout(constant_id = 3) const uint S = 12;             // pairs per slot group (register block rows)
layout(constant_id = 11) const uint R = 4;             // pairs per group for the rest of a k's list (<= S)
layout(constant_id = 4) const uint TN4 = 2;            // groups of 4 output columns per invocation
layout(constant_id = 5) const uint U = 2;              // 4-channel steps per Cin loop iteration
layout(constant_id = 6) const bool VEC_IN = true;      // Cin % 4 == 0: input rows read as RGBA32F
layout(constant_id = 7) const bool VEC_OUT = true;     // Cout % 4 == 0: W, scale, shift, residual, out as vec4
layout(constant_id = 8) const bool AFFINE = false;
layout(constant_id = 9) const bool RESIDUAL = false;
layout(constant_id = 10) const bool RELU = false;
// Every output row has at most one pair (up-sampling maps): rows start as the epilogue of 0 and a pair's
// slot stores its row's final value, instead of a zero fill, a read-modify-write per pair and an epilogue pass.
layout(constant_id = 12) const bool SINGLE = false;
// CPU drivers: the read of the read-modify-write goes through a texel view of the output (one vectorised fetch
// instead of llvmpipe's per-lane scalar SSBO loads). A lane reads only what it wrote itself, and a CPU's memory
// is coherent; GPUs keep the SSBO read (their texel caches need not see this dispatch's writes).
layout(constant_id = 13) const bool OUT_TEXEL = false;
// CPU drivers: each workgroup builds its own block's pair lists (what sparse_conv_pairs.comp does in a
// dispatch of its own), its lanes taking the offsets in turn, then reads them through the texel views after a
// barrier (plain host memory, as for OUT_TEXEL). Saves a dispatch, which weighs on small layers.
// The host takes it only where every lane of the workgroup has columns and one workgroup owns each block.
layout(constant_id = 14) const bool OWN_LISTS = false;
// OWN_LISTS with a workgroup that is one subgroup (the host checks): its lanes meet at a subgroup barrier.
// llvmpipe runs a kernel with a workgroup barrier as a coroutine, slower per FMA.
layout(constant_id = 15) const bool SUBGROUP_SYNC = false;
const uint TN = 4u * TN4;

layout(binding = 0) uniform samplerBuffer feats;
layout(binding = 1) uniform samplerBuffer weight;
layout(binding = 2) uniform isamplerBuffer pairs;   // RG32I [blocks, volume, P] (src, local row)
layout(binding = 3) uniform isamplerBuffer counts;  // R32I [blocks, volume]
layout(binding = 4) uniform samplerBuffer scale;
layout(binding = 5) uniform samplerBuffer shift;
layout(binding = 6) uniform samplerBuffer residual;
layout(std430, binding = 7) buffer Out { vec4 O4[]; };  // [n_out, Cout] (range padded to 16 bytes)
layout(binding = 8) uniform samplerBuffer out_read;     // OUT_TEXEL: the same buffer, read as RGBA32F
layout(std430, binding = 9) writeonly buffer PairsOut { ivec2 pairs_out[]; };  // OWN_LISTS: `pairs`, written
layout(std430, binding = 10) writeonly buffer CountsOut { int counts_out[]; };  // OWN_LISTS: `counts`, written
layout(binding = 11) uniform isamplerBuffer nbr;  // OWN_LISTS: i32 [n_out, volume] neighbour table

layout(push_constant) uniform Push {
  uint n_out, cin, cout, volume;
  uint pool;  // P: output rows per invocation (a push constant, so balanced pools of any size share one pipeline)
} p;

int col4[TN4];  // texel column of group g (clamped into the row; writes skip the clamped groups)
int col[TN];    // scalar column of j (clamped)

#include "sparse_conv_io.glsl"

vec4 load_acc(uint m, uint n0, uint g) {
  if (OUT_TEXEL && VEC_OUT) return texelFetch(out_read, int(m * (p.cout >> 2)) + col4[g]);
  return load_out(m, n0, g);
}

// Adds W[k]-products of the pairs j0 .. j0 + SS - 1 of `list` (n pairs) to their output rows. SS is S or R,
// a constant once inlined, so the slot loops unroll. Slot s takes pair j0 + s; slots past the count repeat
// the last pair and are not added.
void slot_group(const uint k, const int list, const int n, const int j0, const uint SS, const uint m0, const uint n0) {
  const int cin = int(p.cin), cin4 = int(p.cin >> 2);
  const int steps = (cin + int(4u * U) - 1) / int(4u * U);
  int src[S], dst[S];
  [[unroll]] for (uint s = 0u; s < SS; ++s) {
    const ivec2 e = texelFetch(pairs, list + min(j0 + int(s), n - 1)).xy;
    src[s] = e.x;
    dst[s] = e.y;
  }
  vec4 acc[S * TN4];  // acc[s * TN4 + g]: partial sum of slot s, column group g
  [[unroll]] for (uint i = 0u; i < SS * TN4; ++i) acc[i] = vec4(0.0);
  // A do-while (steps >= 1): llvmpipe tests a loop's mask at the bottom, so a `for` runs its body once more,
  // under a dead mask, after the last iteration (one Cin step in 1 + steps wasted).
  int st = 0;
  do {
    // W rows of the U steps first, then per slot its U input texels and one accumulator update per column
    // group over all 4·U channels: llvmpipe turns every assignment inside a loop into a masked select and,
    // with this many accumulators, a spill store, so fewer updates per FMA is most of the speed here.
    vec4 w[U * 4u * TN4];  // w[(u * 4 + q) * TN4 + g] = W[k][c_u + q][columns of group g] (rows past Cin clamped)
    [[unroll]] for (uint u = 0u; u < U; ++u)
      [[unroll]] for (uint q = 0u; q < 4u; ++q)
        [[unroll]] for (uint g = 0u; g < TN4; ++g)
          w[(u * 4u + q) * TN4 + g] = row_cols(weight, int(k) * cin + min((st * int(U) + int(u)) * 4 + int(q), cin - 1), g);
    [[unroll]] for (uint s = 0u; s < SS; ++s) {
      vec4 a[U];
      [[unroll]] for (uint u = 0u; u < U; ++u) {
        const int c = (st * int(U) + int(u)) * 4;  // first of 4 input channels; past Cin they read as zero
        if (VEC_IN) {
          a[u] = texelFetch(feats, src[s] * cin4 + min(c >> 2, cin4 - 1));
          if (c >= cin) a[u] = vec4(0.0);
        } else {
          [[unroll]] for (int q = 0; q < 4; ++q)
            a[u][q] = c + q < cin ? texelFetch(feats, src[s] * cin + min(c + q, cin - 1)).x : 0.0;
        }
      }
      [[unroll]] for (uint g = 0u; g < TN4; ++g) {
        vec4 t = acc[s * TN4 + g];
        [[unroll]] for (uint u = 0u; u < U; ++u) {
          t = fma(vec4(a[u].x), w[(u * 4u) * TN4 + g], t);
          t = fma(vec4(a[u].y), w[(u * 4u + 1u) * TN4 + g], t);
          t = fma(vec4(a[u].z), w[(u * 4u + 2u) * TN4 + g], t);
          t = fma(vec4(a[u].w), w[(u * 4u + 3u) * TN4 + g], t);
        }
        acc[s * TN4 + g] = t;
      }
    }
  } while (++st < steps);
  [[unroll]] for (uint s = 0u; s < SS; ++s) {
    if (j0 + int(s) < n) {
      const uint m = m0 + uint(dst[s]);
      [[unroll]] for (uint g = 0u; g < TN4; ++g)
        store_out(m, n0, g, SINGLE ? epilogue(acc[s * TN4 + g], m, g) : load_acc(m, n0, g) + acc[s * TN4 + g]);
    }
  }
}

void main() {
  const uint n0 = gl_GlobalInvocationID.x * TN;
  if (n0 >= p.cout) return;
  const uint block = (gl_WorkGroupID.y + gl_WorkGroupID.z * gl_NumWorkGroups.y) * gl_WorkGroupSize.y +
                     gl_LocalInvocationID.y;
  const uint P = p.pool, m0 = block * P;
  if (m0 >= p.n_out) return;
  const uint rows = min(P, p.n_out - m0);

  [[unroll]] for (uint g = 0u; g < TN4; ++g) col4[g] = int(min((n0 >> 2) + g, (p.cout >> 2) - 1u));
  [[unroll]] for (uint j = 0u; j < TN; ++j) col[j] = int(min(n0 + j, p.cout - 1u));

  if (OWN_LISTS) {  // the same lists, in the same order, as sparse_conv_pairs.comp
    for (uint k = gl_LocalInvocationID.x; k < p.volume; k += gl_WorkGroupSize.x) {
      const uint id = block * p.volume + k;
      int n = 0;
      for (uint r = 0u; r < rows; ++r) {
        const int src = texelFetch(nbr, int((m0 + r) * p.volume + k)).x;
        if (src >= 0) {
          pairs_out[id * P + uint(n)] = ivec2(src, int(r));
          ++n;
        }
      }
      counts_out[id] = n;
    }
    if (SUBGROUP_SYNC) {
      subgroupMemoryBarrierBuffer();
      subgroupBarrier();
    } else {
      memoryBarrierBuffer();
      barrier();
    }
  }

  load_affine();
  for (uint r = 0u; r < rows; ++r)
    [[unroll]] for (uint g = 0u; g < TN4; ++g)
      store_out(m0 + r, n0, g, SINGLE ? epilogue(vec4(0.0), m0 + r, g) : vec4(0.0));

  uint k = 0u;  // volume >= 1
  do {
    const int list = int((block * p.volume + k) * P);
    const int n = texelFetch(counts, int(block * p.volume + k)).x;
    // Whole groups of S pairs, then the rest in groups of R: a last group of S slots with few pairs would
    // spend the FMAs of all S (coarse layers have only a few pairs per k and block).
    // Guarded do-whiles, not `for`s: see the Cin loop (a taken loop then wastes nothing; one not taken still
    // runs its body once under a dead mask, as an `if` would).
    int j0 = 0;
    if (n >= int(S)) do {
      slot_group(k, list, n, j0, S, m0, n0);
      j0 += int(S);
    } while (j0 + int(S) <= n);
    if (j0 < n) do {
      slot_group(k, list, n, j0, R, m0, n0);
      j0 += int(R);
    } while (j0 < n);
  } while (++k < p.volume);

  if (!SINGLE && (AFFINE || RESIDUAL || RELU)) {
    for (uint r = 0u; r < rows; ++r)
      [[unroll]] for (uint g = 0u; g < TN4; ++g) store_out(m0 + r, n0, g, epilogue(load_acc(m0 + r, n0, g), m0 + r, g));
  }
}
