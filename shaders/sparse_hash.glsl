// Exact coordinate hash table shared by the sparse kernels (src/sparse/sparse_hash.cpp). The table holds
// u32 row indices into a key array of ivec4 coordinates (EMPTY = 0xFFFFFFFF), so every probe compares the
// full (x, y, z) of the stored row: no lossy keys. Linear probing over a power-of-two capacity.
// The including shader declares `Keys` (isamplerBuffer, RGBA32I) and, for lookups, `Table`
// (usamplerBuffer, R32UI) before including this file.
#ifndef ESAM_SPARSE_HASH_GLSL
#define ESAM_SPARSE_HASH_GLSL

const uint ESAM_HASH_EMPTY = 0xFFFFFFFFu;

// Mixes all 96 bits of the coordinate (multiplicative mix, then a murmur3-style finaliser).
uint esam_coord_hash(ivec3 c) {
  uint h = uint(c.x) * 0x9E3779B1u ^ uint(c.y) * 0x85EBCA77u ^ uint(c.z) * 0xC2B2AE3Du;
  h ^= h >> 16u;
  h *= 0x7FEB352Du;
  h ^= h >> 15u;
  h *= 0x846CA68Bu;
  h ^= h >> 16u;
  return h;
}

#ifndef ESAM_HASH_NO_FIND
// Row of Keys equal to c, or -1. Stops at the first EMPTY slot or after a full turn (a full table).
int esam_hash_find(ivec3 c, uint mask) {
  uint s = esam_coord_hash(c) & mask;
  for (uint probe = 0u; probe <= mask; ++probe) {
    const uint r = texelFetch(Table, int(s)).x;
    if (r == ESAM_HASH_EMPTY) return -1;
    if (texelFetch(Keys, int(r)).xyz == c) return int(r);
    s = (s + 1u) & mask;
  }
  return -1;
}
#endif

#endif
