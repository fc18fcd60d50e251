#pragma once
// The global scene map of the online session: a 2 cm voxel grid over the world frame that grows with
// the explored scene. Each occupied voxel is one map point (the mean of the frame points that fell in
// it); merged instance masks are sets of voxel indices, so their memory does not grow with the number of
// frames.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::merge {

class VoxelMap {
 public:
  explicit VoxelMap(float voxel_size = 0.02f);

  // Adds n points (xyz metres, rgb 0–255; rgb may be null) and returns each point's voxel index.
  // A voxel new to the map gets the next index (first-occurrence order, so deterministic). The voxel
  // coordinate is floor(float(x) · float(1/voxel_size)) per axis, as in the model's voxelisation
  // (docs/inference.md §3.1); it must lie within ±2^20 voxels, and coordinates must be finite (otherwise esam::Error).
  std::vector<uint32_t> insert(const float* xyz, const float* rgb, size_t n);

  size_t size() const { return counts_.size(); }
  float voxel_size() const { return voxel_size_; }
  // Mean position and colour of the points that fell in voxel v.
  std::array<float, 3> position(uint32_t v) const;
  std::array<float, 3> color(uint32_t v) const;
  uint32_t count(uint32_t v) const { return counts_[v]; }
  // Integer grid coordinate of voxel v.
  std::array<int32_t, 3> coord(uint32_t v) const {
    return {coords_[3 * size_t(v)], coords_[3 * size_t(v) + 1], coords_[3 * size_t(v) + 2]};
  }
  // Key of the coarse cell (factor × factor × factor voxels) containing voxel v; equal keys ⇔ same cell.
  uint64_t cell_key(uint32_t v, int factor) const;

  // Bytes held by the map (hash table slots and per-voxel accumulators), exact.
  size_t memory_bytes() const;

 private:
  uint32_t find_or_add(uint64_t key);
  void grow();

  float voxel_size_, inv_voxel_size_;
  std::vector<uint64_t> slot_keys_;  // open addressing, power-of-two capacity, load ≤ 1/2
  std::vector<uint32_t> slot_values_;
  std::vector<double> sums_;  // per voxel x, y, z, r, g, b
  std::vector<uint32_t> counts_;
  std::vector<int32_t> coords_;  // per voxel x, y, z
};

}  // namespace esam::merge
