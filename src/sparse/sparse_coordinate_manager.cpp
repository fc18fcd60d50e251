#include "esam/sparse/coordinate_manager.h"

#include "esam/error.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

CoordinateManager::CoordinateManager(gpu::Context& ctx, VkDeviceSize arena_block_bytes)
    : arena_(ctx, "kernel maps", gpu::MemoryKind::device, arena_block_bytes) {}

CoordinateManager::SetKey CoordinateManager::set_key(const gpu::Tensor& coords) {
  require(coords.view.valid(), "CoordinateManager", "coordinate tensor has no memory");
  return {coords.view.buffer(), coords.view.offset, coords.shape.empty() ? 0 : coords.shape[0]};
}

const KernelMap& CoordinateManager::submanifold(gpu::Recorder& rec, const gpu::Tensor& coords, uint32_t stride,
                                                uint32_t K, uint32_t dilation) {
  const SetKey s = set_key(coords);
  const MapKey key{0, s, s, K, dilation, stride};
  auto it = maps_.find(key);
  if (it != maps_.end()) {
    hits_++;
    return *it->second;
  }
  // K = 1 is the identity (no lookups); bad coordinates get submanifold_map's error.
  const bool lookups = K > 1 && K % 2 == 1 && detail::coord_rows(coords, "submanifold_map", "coords") > 0;
  const CoordHash* h = lookups ? &hash(rec, coords) : nullptr;
  auto m = std::make_unique<KernelMap>(submanifold_map(rec, arena_, coords, stride, K, dilation, h));
  built_++;
  return *maps_.emplace(key, std::move(m)).first->second;
}

const Downsampling& CoordinateManager::downsample(gpu::Recorder& rec, const gpu::Tensor& coords, uint32_t stride) {
  const SetKey s = set_key(coords);
  const MapKey key{1, s, s, 2, 1, stride};
  auto it = downs_.find(key);
  if (it != downs_.end()) {
    hits_++;
    return *it->second;
  }
  auto d = std::make_unique<Downsampling>(downsample_map(rec, arena_, coords, stride));
  built_++;
  if (d->hash.capacity > 0) hashes_.emplace(set_key(d->coords), d->hash);
  return *downs_.emplace(key, std::move(d)).first->second;
}

const KernelMap& CoordinateManager::upsample(gpu::Recorder& rec, const gpu::Tensor& coarse_coords,
                                             const gpu::Tensor& fine_coords, uint32_t fine_stride) {
  const MapKey key{2, set_key(coarse_coords), set_key(fine_coords), 2, 1, fine_stride};
  auto it = maps_.find(key);
  if (it != maps_.end()) {
    hits_++;
    return *it->second;
  }
  const bool lookups = detail::coord_rows(coarse_coords, "upsample_map", "coarse_coords") > 0 &&
                       detail::coord_rows(fine_coords, "upsample_map", "fine_coords") > 0;
  const CoordHash* h = lookups ? &hash(rec, coarse_coords) : nullptr;
  auto m = std::make_unique<KernelMap>(upsample_map(rec, arena_, coarse_coords, fine_coords, fine_stride, h));
  built_++;
  return *maps_.emplace(key, std::move(m)).first->second;
}

const CoordHash& CoordinateManager::hash(gpu::Recorder& rec, const gpu::Tensor& coords) {
  const SetKey s = set_key(coords);
  auto it = hashes_.find(s);
  if (it != hashes_.end()) return it->second;
  hashes_built_++;
  // hash_capacity(n) >= 2n slots: every insert finds one, so the table is complete without an overflow check.
  return hashes_.emplace(s, hash_build(rec, coords, 0, &arena_)).first->second;
}

void CoordinateManager::reset() {
  maps_.clear();
  downs_.clear();
  hashes_.clear();
  arena_.reset();
}

}  // namespace esam::sparse
