#version 450
// Radix sort, pass step 1: every invocation owns one chunk of 4·VECS consecutive keys and counts the
// digits (key >> shift) & mask in it. The counts go to a digit-major matrix counts[digit][chunk], so
// that its exclusive scan gives each (digit, chunk) its first output position. See src/ops/sort.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(constant_id = 1) const uint VECS = 16;  // RGBA32UI key fetches per chunk

layout(binding = 0) uniform usamplerBuffer keys;  // RGBA32UI view over n keys
layout(std430, binding = 1) writeonly buffer Counts { uint counts[]; };

layout(push_constant) uniform Push {
  uint n;
  uint shift;
  uint mask;    // radix - 1 (the digit has at most 4 bits)
  uint chunks;  // ceil(n / (4·VECS))
} p;

// cnt[q][r] counts digit 4q + r: four vector compares per key instead of an indexed local array.
uvec4 cnt0 = uvec4(0u), cnt1 = uvec4(0u), cnt2 = uvec4(0u), cnt3 = uvec4(0u);

void count(uint digit) {
  const uvec4 d = uvec4(digit);
  cnt0 += uvec4(equal(d, uvec4(0u, 1u, 2u, 3u)));
  cnt1 += uvec4(equal(d, uvec4(4u, 5u, 6u, 7u)));
  cnt2 += uvec4(equal(d, uvec4(8u, 9u, 10u, 11u)));
  cnt3 += uvec4(equal(d, uvec4(12u, 13u, 14u, 15u)));
}

void store(uint digit, uint chunk, uint value) {
  if (digit <= p.mask) counts[digit * p.chunks + chunk] = value;
}

void main() {
  const uint chunk = esam_flat_invocation();
  if (chunk >= p.chunks) return;
  const uint first = chunk * 4u * VECS;
  const int last = int((p.n - 1u) >> 2u);
  for (uint j = 0u; j < VECS; ++j) {
    const uint e = first + 4u * j;
    // Keys at or past n get digit 16, which matches no counter (no per-key branch).
    const uvec4 d = (texelFetch(keys, min(int(e >> 2u), last)) >> p.shift) & p.mask;
    const uvec4 digit = mix(uvec4(16u), d, lessThan(uvec4(e) + uvec4(0u, 1u, 2u, 3u), uvec4(p.n)));
    count(digit.x);
    count(digit.y);
    count(digit.z);
    count(digit.w);
  }
  for (uint r = 0u; r < 4u; ++r) {
    store(r, chunk, cnt0[r]);
    store(4u + r, chunk, cnt1[r]);
    store(8u + r, chunk, cnt2[r]);
    store(12u + r, chunk, cnt3[r]);
  }
}
