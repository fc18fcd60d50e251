#pragma once
// Magic numbers for shaders/fast_div.glsl: floor(n / d) = umulhi(n, magic) >> shift for 0 <= n < 2^31
// (Granlund & Montgomery 1994, thm. 4.2 with N = 31: magic = floor(2^(31+l) / d) + 1, l = ceil(log2 d),
// which fits 32 bits). d = 1 is encoded as magic 0.
#include <bit>
#include <cstdint>

namespace esam::ops::detail {

struct FastDiv {
  uint32_t magic = 0, shift = 0;
};

inline FastDiv fast_div(uint32_t d) {
  if (d <= 1) return {};
  const uint32_t l = 32 - uint32_t(std::countl_zero(d - 1));  // ceil(log2 d) >= 1
  const uint64_t m = ((uint64_t(1) << (31 + l)) / d) + 1;
  return {uint32_t(m), l - 1};
}

// The same arithmetic on the host, for tests.
inline uint32_t fast_div_apply(uint32_t n, FastDiv f) {
  if (f.magic == 0) return n;
  return uint32_t((uint64_t(n) * f.magic) >> 32) >> f.shift;
}

}  // namespace esam::ops::detail
