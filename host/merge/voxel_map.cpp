#include "merge/voxel_map.h"

#include <cmath>
#include <string>

#include "esam/error.h"

namespace esam::merge {

namespace {

constexpr uint64_t kEmpty = ~uint64_t(0);
constexpr int64_t kLimit = int64_t(1) << 20;

// 21 bits per axis (offset by 2^20) → one 63-bit key; never equal to kEmpty.
uint64_t pack(int64_t x, int64_t y, int64_t z) {
  return (uint64_t(x + kLimit) << 42) | (uint64_t(y + kLimit) << 21) | uint64_t(z + kLimit);
}

// splitmix64 finaliser: spreads neighbouring voxel keys over the table.
uint64_t mix(uint64_t k) {
  k ^= k >> 30;
  k *= 0xbf58476d1ce4e5b9ull;
  k ^= k >> 27;
  k *= 0x94d049bb133111ebull;
  return k ^ (k >> 31);
}

}  // namespace

VoxelMap::VoxelMap(float voxel_size) : voxel_size_(voxel_size), inv_voxel_size_(1.0f / voxel_size) {
  require(voxel_size > 0 && std::isfinite(voxel_size), "VoxelMap", "voxel size must be positive");
  slot_keys_.assign(1024, kEmpty);
  slot_values_.assign(1024, 0);
}

void VoxelMap::grow() {
  std::vector<uint64_t> keys(slot_keys_.size() * 2, kEmpty);
  std::vector<uint32_t> values(keys.size(), 0);
  const uint64_t mask = keys.size() - 1;
  for (size_t s = 0; s < slot_keys_.size(); ++s) {
    if (slot_keys_[s] == kEmpty) continue;
    uint64_t h = mix(slot_keys_[s]) & mask;
    while (keys[h] != kEmpty) h = (h + 1) & mask;
    keys[h] = slot_keys_[s];
    values[h] = slot_values_[s];
  }
  slot_keys_.swap(keys);
  slot_values_.swap(values);
}

uint32_t VoxelMap::find_or_add(uint64_t key) {
  const uint64_t mask = slot_keys_.size() - 1;
  uint64_t h = mix(key) & mask;
  while (slot_keys_[h] != kEmpty) {
    if (slot_keys_[h] == key) return slot_values_[h];
    h = (h + 1) & mask;
  }
  const uint32_t v = uint32_t(counts_.size());
  slot_keys_[h] = key;
  slot_values_[h] = v;
  counts_.push_back(0);
  sums_.insert(sums_.end(), 6, 0.0);
  for (int a = 2; a >= 0; --a) coords_.push_back(int32_t(int64_t((key >> (21 * a)) & ((1u << 21) - 1)) - kLimit));
  if (2 * counts_.size() > slot_keys_.size()) grow();
  return v;
}

std::vector<uint32_t> VoxelMap::insert(const float* xyz, const float* rgb, size_t n) {
  std::vector<uint32_t> index(n);
  for (size_t i = 0; i < n; ++i) {
    int64_t c[3];
    for (int a = 0; a < 3; ++a) {
      const float x = xyz[3 * i + a];
      // (explicit ifs: the messages are built only on failure, this loop runs per point)
      if (!std::isfinite(x)) fail("VoxelMap::insert", "point " + std::to_string(i) + " has a non-finite coordinate");
      const double q = std::floor(double(x * inv_voxel_size_));
      if (!(q >= -double(kLimit) && q < double(kLimit)))
        fail("VoxelMap::insert",
             "point " + std::to_string(i) + " lies beyond ±2^20 voxels (" + std::to_string(x) + " m)");
      c[a] = int64_t(q);
    }
    const uint32_t v = find_or_add(pack(c[0], c[1], c[2]));
    index[i] = v;
    double* s = &sums_[6 * size_t(v)];
    for (int a = 0; a < 3; ++a) s[a] += xyz[3 * i + a];
    if (rgb)
      for (int a = 0; a < 3; ++a) s[3 + a] += rgb[3 * i + a];
    ++counts_[v];
  }
  return index;
}

std::array<float, 3> VoxelMap::position(uint32_t v) const {
  const double* s = &sums_[6 * size_t(v)];
  const double n = counts_[v];
  return {float(s[0] / n), float(s[1] / n), float(s[2] / n)};
}

std::array<float, 3> VoxelMap::color(uint32_t v) const {
  const double* s = &sums_[6 * size_t(v)];
  const double n = counts_[v];
  return {float(s[3] / n), float(s[4] / n), float(s[5] / n)};
}

uint64_t VoxelMap::cell_key(uint32_t v, int factor) const {
  int64_t c[3];
  for (int a = 0; a < 3; ++a) {
    const int64_t x = coords_[3 * size_t(v) + a];
    c[a] = (x >= 0 ? x : x - factor + 1) / factor;  // floor division
  }
  return pack(c[0], c[1], c[2]);
}

size_t VoxelMap::memory_bytes() const {
  return slot_keys_.capacity() * sizeof(uint64_t) + slot_values_.capacity() * sizeof(uint32_t) +
         sums_.capacity() * sizeof(double) + counts_.capacity() * sizeof(uint32_t) +
         coords_.capacity() * sizeof(int32_t);
}

}  // namespace esam::merge
