#pragma once
// One instance of the online merger's state (docs/inference.md §7.2): attributes kept as running means over its
// merged observations, and its mask as the set of global map voxels it covers.
#include <array>
#include <cstdint>
#include <vector>

namespace esam::merge {

struct MergedInstance {
  std::vector<uint32_t> voxels;  // map voxel indices, sorted ascending, unique
  std::vector<uint64_t> cells;   // coarse cells it touches, sorted unique (geometric rule only)
  // With mask voting on (MergerOptions::mask_vote > 0), aligned with voxels: of this instance's
  // observations, how many had the voxel in their mask (hits) and how many sampled it at all (seen).
  std::vector<uint32_t> hits, seen;
  float score = 0;
  int32_t label = 0;                         // never changed after registration
  std::array<float, 6> box{};                // corners x1, y1, z1, x2, y2, z2 (running mean of corners)
  std::vector<float> feature;                // merge feature F (running mean of unit vectors, not re-normalised)
  std::vector<float> query;                  // object query (running mean)
  uint32_t count = 0;                        // merges so far (n_m of docs/inference.md §7.4)
  uint32_t first_frame = 0, last_frame = 0;  // frame indices (as pushed) of its first and last observation
};

}  // namespace esam::merge
