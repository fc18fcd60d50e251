// Division by a runtime-constant divisor without an integer divide (SIMD CPUs such as lavapipe's
// llvmpipe run a vector udiv as one scalar division per lane): q = umulhi(n, magic) >> shift, with
// magic/shift from ops::detail::fast_div (src/ops/fast_div.h). Exact for n < 2^31; magic 0 means d = 1.
#ifndef ESAM_FAST_DIV_GLSL
#define ESAM_FAST_DIV_GLSL

uint esam_fast_div(uint n, uint magic, uint shift) {
  if (magic == 0u) return n;
  uint hi, lo;
  umulExtended(n, magic, hi, lo);
  return hi >> shift;
}

#endif
