#pragma once
// CPU references for the sparse ops, written from the definitions (docs/inference.md §3.1–3.2) with std::map. The
// orders they produce are the documented ones: first occurrence in the input.
#include <array>
#include <cstdint>
#include <vector>

namespace esam::ref {

using Coord = std::array<int32_t, 3>;

// floor(a / m) for m > 0, rounding toward -inf.
int32_t floor_div(int32_t a, int32_t m);

struct VoxelRef {
  std::vector<Coord> coords;         // first-occurrence order
  std::vector<double> feats;         // [V, C] means
  std::vector<int32_t> point_voxel;  // [N]
};
// points [N*3], feats [N*C]; c = floor(float(x) * float(1 / voxel_size)).
VoxelRef voxelize(const std::vector<float>& points, const std::vector<float>& feats, uint32_t C, float voxel_size);

// neighbors[o * K³ + k] = index of coords[o] + (i_k - centre) * step (centre K/2 for odd K, 0 for even), or -1.
std::vector<int32_t> kernel_map(const std::vector<Coord>& in, const std::vector<Coord>& out, uint32_t K, int32_t step);

struct DownRef {
  std::vector<Coord> coords;       // unique(floor(c / 2s) * 2s), first-occurrence order
  std::vector<int32_t> neighbors;  // [n_out, 8]
};
DownRef downsample(const std::vector<Coord>& in, uint32_t stride);

// [n_fine, 8]: for fine p, q = floor(p / 2s) * 2s; neighbors[p, k(i = (p - q) / s)] = index of q in coarse.
std::vector<int32_t> upsample(const std::vector<Coord>& coarse, const std::vector<Coord>& fine, uint32_t fine_stride);

}  // namespace esam::ref
