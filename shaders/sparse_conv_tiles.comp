#version 450
// Sparse convolution over tiles of mask-sorted output rows (MinkowskiEngine semantics,
// docs/inference.md §3.2): out[o] = relu?((Σ_k in[nbr[o][k]] · W[k]) · scale + shift + residual[o]).
// The kernel offsets are split into parts of part_volume offsets; one dispatch per part, in order. The tile plan
// (shaders/sparse_tile_keys.comp + a stable sort) lists each part's rows sorted by which of the part's offsets
// they have, so the T rows of a tile share most offsets. An invocation owns T rows × 4·TN4 columns: for each
// offset that any row of its tile has, it fetches W[k] once for all T rows (a row without that offset reads
// zeros and adds exactly nothing), keeping the T partial sums in registers over all offsets and channels;
// a part after the first starts from the sums the previous parts stored. So every output element is one fma
// chain over its present offsets in ascending k, whatever the tiles: deterministic without atomics, and one
// store per row and part instead of one read-modify-write per pair.
// The map builders plan small up-sampling maps, in one part (where this runs faster than the pair-list kernel
// on lavapipe; esam/sparse/sparse_tile_plan.h). Rows of a tile share their offsets, so the offset loop is
// uniform; it walks the set bits of the tile's mask
// (llvmpipe runs an `if` body under a mask even when no lane is active, so skipping must be a loop exit).
#extension GL_EXT_control_flow_attributes : require

layout(local_size_x_id = 0) in;                   // lanes along Cout (they share the tile)
layout(constant_id = 3) const uint T = 12;        // rows per tile
layout(constant_id = 4) const uint TN4 = 2;       // groups of 4 output columns per invocation
layout(constant_id = 5) const uint U = 2;         // 4-channel steps per Cin loop iteration
layout(constant_id = 6) const bool VEC_IN = true;   // Cin % 4 == 0: input rows read as RGBA32F
layout(constant_id = 7) const bool VEC_OUT = true;  // Cout % 4 == 0: W, scale, shift, residual, out as vec4
layout(constant_id = 8) const bool AFFINE = false;  // the epilogue flags are set for the last part only
layout(constant_id = 9) const bool RESIDUAL = false;
layout(constant_id = 10) const bool RELU = false;
layout(constant_id = 11) const bool ACCUMULATE = false;  // not the first part: continue the stored sums
const uint TN = 4u * TN4;

layout(binding = 0) uniform samplerBuffer feats;
layout(binding = 1) uniform samplerBuffer weight;
layout(binding = 2) uniform isamplerBuffer nbr;    // R32I [n_out, volume]
layout(binding = 3) uniform usamplerBuffer order;  // R32UI [parts, n_out]: q·n_out + row, sorted by mask
layout(binding = 4) uniform samplerBuffer scale;
layout(binding = 5) uniform samplerBuffer shift;
layout(binding = 6) uniform samplerBuffer residual;
layout(std430, binding = 7) buffer Out { vec4 O4[]; };  // [n_out, Cout] (range padded to 16 bytes)

layout(push_constant) uniform Push {
  uint n_out, cin, cout, volume;
  uint part, part_volume;
} p;

int col4[TN4];  // texel column of group g (clamped into the row; writes skip the clamped groups)
int col[TN];    // scalar column of j (clamped)

#include "sparse_conv_io.glsl"

void main() {
  const uint n0 = gl_GlobalInvocationID.x * TN;
  if (n0 >= p.cout) return;
  const uint t0 = (gl_WorkGroupID.y + gl_WorkGroupID.z * gl_NumWorkGroups.y) * T;
  if (t0 >= p.n_out) return;
  [[unroll]] for (uint g = 0u; g < TN4; ++g) col4[g] = int(min((n0 >> 2) + g, (p.cout >> 2) - 1u));
  [[unroll]] for (uint j = 0u; j < TN; ++j) col[j] = int(min(n0 + j, p.cout - 1u));

  // The tile's rows (the last tile repeats its last row, never stored) and the offsets any of them has.
  const int base = int(p.part * p.n_out);
  const uint k0 = p.part * p.part_volume, kn = min(p.part_volume, p.volume - k0);
  int row[T];
  bool valid[T];
  [[unroll]] for (uint s = 0u; s < T; ++s) {
    valid[s] = t0 + s < p.n_out;
    row[s] = int(texelFetch(order, base + int(min(t0 + s, p.n_out - 1u))).x) - base;
  }
  // Selects and bit arithmetic instead of && and ?: on fetches, which glslang turns into branches (llvmpipe
  // runs every branch under a mask).
  uint bits = 0u;
  for (uint j = 0u; j < kn; ++j)
    [[unroll]] for (uint s = 0u; s < T; ++s) {
      const int nb = texelFetch(nbr, row[s] * int(p.volume) + int(k0 + j)).x;
      bits |= (uint(nb >= 0) & uint(valid[s])) << j;
    }

  vec4 acc[T * TN4];  // acc[s * TN4 + g]: row s, column group g
  [[unroll]] for (uint s = 0u; s < T; ++s)
    [[unroll]] for (uint g = 0u; g < TN4; ++g) acc[s * TN4 + g] = ACCUMULATE ? load_out(uint(row[s]), n0, g) : vec4(0.0);

  const int cin = int(p.cin), cin4 = int(p.cin >> 2);
  const int steps = (cin + int(4u * U) - 1) / int(4u * U);
  // Do-whiles: llvmpipe tests a loop's mask at the bottom, so a `for` or `while` runs its body once more, under
  // a dead mask, after its last iteration (here a whole offset's fetches and one Cin step).
  if (bits != 0u) do {
    const uint k = k0 + uint(findLSB(bits));
    bits &= bits - 1u;
    int src[T];    // input row (0 where absent: a valid address)
    bool have[T];  // the row has offset k
    [[unroll]] for (uint s = 0u; s < T; ++s) {
      const int nb = texelFetch(nbr, row[s] * int(p.volume) + int(k)).x;
      have[s] = (uint(nb >= 0) & uint(valid[s])) != 0u;
      src[s] = max(nb, 0);
    }
    int st = 0;
    do {
      // W rows of the U steps first, then one accumulator update per column group over all 4·U channels
      // (llvmpipe makes each update of a loop-carried value a masked select and a spill store; the same
      // products in the same order). W rows past Cin are zero (the input's clamped reads there are then
      // multiplied by zero).
      vec4 w[U * 4u * TN4];  // w[(u * 4 + q) * TN4 + g] = W[k][c_u + q][columns of group g]
      [[unroll]] for (uint u = 0u; u < U; ++u)
        [[unroll]] for (uint q = 0u; q < 4u; ++q) {
          const int cq = (st * int(U) + int(u)) * 4 + int(q);
          [[unroll]] for (uint g = 0u; g < TN4; ++g) {
            const vec4 wq = row_cols(weight, int(k) * cin + min(cq, cin - 1), g);
            w[(u * 4u + q) * TN4 + g] = cq < cin ? wq : vec4(0.0);
          }
        }
      [[unroll]] for (uint s = 0u; s < T; ++s) {
        vec4 a[U];
        [[unroll]] for (uint u = 0u; u < U; ++u) {
          const int c = (st * int(U) + int(u)) * 4;  // first of 4 input channels; past Cin they read as zero
          if (VEC_IN) {
            a[u] = texelFetch(feats, src[s] * cin4 + min(c >> 2, cin4 - 1));
          } else {
            [[unroll]] for (int q = 0; q < 4; ++q) a[u][q] = texelFetch(feats, src[s] * cin + min(c + q, cin - 1)).x;
          }
          const vec4 zero = vec4(0.0);
          a[u] = have[s] ? a[u] : zero;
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
  } while (bits != 0u);

  load_affine();
  [[unroll]] for (uint s = 0u; s < T; ++s) {
    if (!valid[s]) continue;
    [[unroll]] for (uint g = 0u; g < TN4; ++g) store_out(uint(row[s]), n0, g, epilogue(acc[s * TN4 + g], uint(row[s]), g));
  }
}
