// Loading for the scan kernels: four consecutive u32 elements from an RGBA32UI texel buffer.
#ifndef ESAM_SCAN_LOAD_GLSL
#define ESAM_SCAN_LOAD_GLSL

// Elements e..e+3 (e a multiple of 4, n > 0) with those at or past n read as 0; with `predicate`
// each element becomes 1 when nonzero (stream compaction counts kept elements). The fetch index is
// clamped because an out-of-range texel fetch is undefined without robustness features.
uvec4 esam_load_u32x4(usamplerBuffer buf, uint e, uint n, bool predicate) {
  const int last = int((n - 1u) >> 2u);
  uvec4 x = texelFetch(buf, min(int(e >> 2u), last));
  if (predicate) x = uvec4(notEqual(x, uvec4(0u)));
  return x * uvec4(lessThan(uvec4(e) + uvec4(0u, 1u, 2u, 3u), uvec4(n)));
}

#endif
