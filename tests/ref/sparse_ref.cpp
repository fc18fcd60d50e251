#include "ref/sparse_ref.h"

#include <cmath>
#include <map>

namespace esam::ref {

int32_t floor_div(int32_t a, int32_t m) {
  int32_t q = a / m;
  if (a % m != 0 && a < 0) --q;
  return q;
}

namespace {
// Index of c in `index`, adding it (in first-occurrence order) when new.
int32_t intern(std::map<Coord, int32_t>& index, std::vector<Coord>& order, const Coord& c) {
  auto [it, added] = index.emplace(c, int32_t(order.size()));
  if (added) order.push_back(c);
  return it->second;
}
}  // namespace

VoxelRef voxelize(const std::vector<float>& points, const std::vector<float>& feats, uint32_t C, float voxel_size) {
  const float inv = float(1.0 / double(voxel_size));
  const size_t N = points.size() / 3;
  VoxelRef r;
  std::map<Coord, int32_t> index;
  for (size_t i = 0; i < N; ++i) {
    Coord c;
    for (int a = 0; a < 3; ++a) {
      const float v = points[3 * i + a] * inv;  // float32 product, as the reference implementation
      c[a] = int32_t(std::floor(v));
    }
    r.point_voxel.push_back(intern(index, r.coords, c));
  }
  r.feats.assign(r.coords.size() * C, 0.0);
  std::vector<double> count(r.coords.size(), 0.0);
  for (size_t i = 0; i < N; ++i) {
    const size_t v = size_t(r.point_voxel[i]);
    for (uint32_t c = 0; c < C; ++c) r.feats[v * C + c] += feats[i * C + c];
    count[v] += 1;
  }
  for (size_t v = 0; v < count.size(); ++v)
    for (uint32_t c = 0; c < C; ++c) r.feats[v * C + c] /= count[v];
  return r;
}

std::vector<int32_t> kernel_map(const std::vector<Coord>& in, const std::vector<Coord>& out, uint32_t K, int32_t step) {
  std::map<Coord, int32_t> index;
  for (size_t i = 0; i < in.size(); ++i) index.emplace(in[i], int32_t(i));
  const int32_t centre = K % 2 ? int32_t(K / 2) : 0;
  const uint32_t vol = K * K * K;
  std::vector<int32_t> nb(out.size() * vol, -1);
  for (size_t o = 0; o < out.size(); ++o)
    for (uint32_t k = 0; k < vol; ++k) {
      const int32_t i[3] = {int32_t(k % K), int32_t(k / K % K), int32_t(k / (K * K))};
      Coord c;
      for (int a = 0; a < 3; ++a) c[a] = out[o][a] + (i[a] - centre) * step;
      auto it = index.find(c);
      if (it != index.end()) nb[o * vol + k] = it->second;
    }
  return nb;
}

DownRef downsample(const std::vector<Coord>& in, uint32_t stride) {
  const int32_t m = int32_t(2 * stride);
  DownRef r;
  std::map<Coord, int32_t> index;
  for (const Coord& c : in) {
    Coord q;
    for (int a = 0; a < 3; ++a) q[a] = floor_div(c[a], m) * m;
    intern(index, r.coords, q);
  }
  r.neighbors = kernel_map(in, r.coords, 2, int32_t(stride));  // output o gathers o + i·s
  return r;
}

std::vector<int32_t> upsample(const std::vector<Coord>& coarse, const std::vector<Coord>& fine, uint32_t fine_stride) {
  const int32_t s = int32_t(fine_stride), m = 2 * s;
  std::map<Coord, int32_t> index;
  for (size_t i = 0; i < coarse.size(); ++i) index.emplace(coarse[i], int32_t(i));
  std::vector<int32_t> nb(fine.size() * 8, -1);
  for (size_t p = 0; p < fine.size(); ++p) {
    Coord q;
    int32_t k = 0;
    for (int a = 0; a < 3; ++a) {
      q[a] = floor_div(fine[p][a], m) * m;
      k += ((fine[p][a] - q[a]) / s) << a;
    }
    auto it = index.find(q);
    if (it != index.end()) nb[p * 8 + size_t(k)] = it->second;
  }
  return nb;
}

}  // namespace esam::ref
