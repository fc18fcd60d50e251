#pragma once
// The generator's only source of randomness: splitmix64 (Steele, Lea & Flood 2014), written here so
// that output is bit-identical across standard libraries (std:: distributions are not specified
// bit-exactly). Per-pixel noise uses a stateless hash of (stream, index) so that results do not depend
// on the order, or the number of threads, in which pixels are processed.
#include <cmath>
#include <cstdint>
#include <utility>

namespace esam::synth {

inline uint64_t splitmix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// A well-mixed 64-bit key for (a, b): used to derive independent streams (scene, frame, pixel, preset).
inline uint64_t hash_combine(uint64_t a, uint64_t b) {
  uint64_t s = a ^ (b * 0xD6E8FEB86659FD93ull + 0x632BE59BD9B4E019ull);
  return splitmix64(s);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(seed) {}
  uint64_t next() { return splitmix64(state_); }
  // Uniform in [0, 1) from the top 53 bits.
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive); the modulo bias (< 2^-40 for small ranges) is irrelevant here.
  int integer(int lo, int hi) { return lo + int(next() % uint64_t(hi - lo + 1)); }
  bool chance(double p) { return uniform() < p; }
  // Standard normal by Box–Muller (one value per call; the second is discarded for simplicity).
  double normal() { return normal_pair().first; }
  // Two independent standard normals (both Box–Muller outputs: half the log / trig calls).
  std::pair<double, double> normal_pair() {
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1)), a = 6.283185307179586 * u2;
    return {r * std::cos(a), r * std::sin(a)};
  }

 private:
  uint64_t state_;
};

}  // namespace esam::synth
