#pragma once
// The tests' seeded generator: splitmix64, small, portable and the same sequence everywhere.
#include <cstdint>

namespace esam::test {

struct SplitMix64 {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double unit() { return double(next() >> 11) * 0x1.0p-53; }   // [0, 1)
  uint32_t below(uint32_t n) { return uint32_t(next() % n); }  // bias irrelevant for test data
  float range(double lo, double hi) { return float(lo + unit() * (hi - lo)); }
};

}  // namespace esam::test
