#version 450
// Radix sort, pass step 2: every invocation re-reads its chunk of 4·VECS keys in order and writes each
// element to offsets[digit][chunk] + (elements of the same digit before it in the chunk). Offsets are
// the exclusive scan of the digit-major count matrix, so the pass is stable by construction: chunks
// are visited in order within each digit and elements in order within each chunk.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 1) const uint VECS = 16;   // RGBA32UI key fetches per chunk
layout(constant_id = 2) const bool IOTA = false;  // the payload is the element index (argsort, first pass)

layout(binding = 0) uniform usamplerBuffer keys;     // RGBA32UI view over n keys
layout(binding = 1) uniform usamplerBuffer values;   // RGBA32UI view over n payloads (unused with IOTA)
layout(binding = 2) uniform usamplerBuffer offsets;  // R32UI, [radix][chunks]
layout(std430, binding = 3) writeonly buffer KeysOut { uint keys_out[]; };
layout(std430, binding = 4) writeonly buffer ValuesOut { uint values_out[]; };

layout(push_constant) uniform Push {
  uint n;
  uint shift;
  uint mask;
  uint chunks;
} p;

// Next output position per digit: pos[q][r] belongs to digit 4q + r.
uvec4 pos0, pos1, pos2, pos3;

void place(uint key, uint value) {
  const uvec4 d = uvec4((key >> p.shift) & p.mask);
  const uvec4 m0 = uvec4(equal(d, uvec4(0u, 1u, 2u, 3u))), m1 = uvec4(equal(d, uvec4(4u, 5u, 6u, 7u)));
  const uvec4 m2 = uvec4(equal(d, uvec4(8u, 9u, 10u, 11u))), m3 = uvec4(equal(d, uvec4(12u, 13u, 14u, 15u)));
  const uvec4 t = pos0 * m0 + pos1 * m1 + pos2 * m2 + pos3 * m3;  // selects pos[digit] without indexing
  const uint at = t.x + t.y + t.z + t.w;
  keys_out[at] = key;
  values_out[at] = value;
  pos0 += m0;
  pos1 += m1;
  pos2 += m2;
  pos3 += m3;
}

uint first_position(uint digit, uint chunk) {
  return digit <= p.mask ? texelFetch(offsets, int(digit * p.chunks + chunk)).x : 0u;
}

void main() {
  const uint chunk = esam_flat_invocation();
  if (chunk >= p.chunks) return;
  pos0 = uvec4(first_position(0u, chunk), first_position(1u, chunk), first_position(2u, chunk), first_position(3u, chunk));
  pos1 = uvec4(first_position(4u, chunk), first_position(5u, chunk), first_position(6u, chunk), first_position(7u, chunk));
  pos2 = uvec4(first_position(8u, chunk), first_position(9u, chunk), first_position(10u, chunk), first_position(11u, chunk));
  pos3 = uvec4(first_position(12u, chunk), first_position(13u, chunk), first_position(14u, chunk), first_position(15u, chunk));
  const uint first = chunk * 4u * VECS;
  const int last = int((p.n - 1u) >> 2u);
  for (uint j = 0u; j < VECS; ++j) {
    const uint e = first + 4u * j;
    const int t = min(int(e >> 2u), last);
    const uvec4 k = texelFetch(keys, t);
    const uvec4 v = IOTA ? uvec4(e) + uvec4(0u, 1u, 2u, 3u) : texelFetch(values, t);
    if (e < p.n) place(k.x, v.x);
    if (e + 1u < p.n) place(k.y, v.y);
    if (e + 2u < p.n) place(k.z, v.z);
    if (e + 3u < p.n) place(k.w, v.w);
  }
}
