#pragma once
// Shared helpers of the KernelSparse* suites: random coordinate sets and coordinate upload/download.
#include <algorithm>
#include <random>
#include <set>

#include "harness.h"
#include "ref/sparse_ref.h"

namespace esam::test {

// n distinct coordinates, multiples of `stride`, each axis in [lo, lo + span) voxels of that stride
// (lo may be negative), in random order.
inline std::vector<ref::Coord> random_coords(size_t n, uint32_t seed, uint32_t stride, int32_t lo, int32_t span) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> d(0, span - 1);
  std::set<ref::Coord> seen;
  std::vector<ref::Coord> out;
  while (out.size() < n) {
    ref::Coord c{(lo + d(rng)) * int32_t(stride), (lo + d(rng)) * int32_t(stride), (lo + d(rng)) * int32_t(stride)};
    if (seen.insert(c).second) out.push_back(c);
  }
  return out;
}

inline gpu::Tensor upload_coords(const std::vector<ref::Coord>& c) {
  std::vector<int32_t> v;
  for (const auto& x : c) v.insert(v.end(), {x[0], x[1], x[2], 0});
  return upload(gpu::DType::i32, {int64_t(c.size()), 4}, v);
}

inline std::vector<ref::Coord> download_coords(const gpu::Tensor& t) {
  auto v = download<int32_t>(t);
  std::vector<ref::Coord> out;
  for (size_t i = 0; i + 3 < v.size() + 0 && i < size_t(t.shape[0]) * 4; i += 4) {
    EXPECT_EQ(v[i + 3], 0) << "coordinate row " << i / 4 << " has a nonzero 4th lane";
    out.push_back({v[i], v[i + 1], v[i + 2]});
  }
  return out;
}

// Coordinates as flat ints for expect_equal.
inline std::vector<int32_t> flat(const std::vector<ref::Coord>& c) {
  std::vector<int32_t> v;
  for (const auto& x : c) v.insert(v.end(), x.begin(), x.end());
  return v;
}

}  // namespace esam::test
