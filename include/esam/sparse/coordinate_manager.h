#pragma once
// Per-frame coordinate manager (MinkowskiEngine's CoordinateManager role): builds each kernel map once
// and hands the same map to every convolution that needs it, keyed by the input (and output) coordinate
// set, kernel size, dilation and tensor stride. A U-Net frame asks for the stride-1 K=3 map of a level
// for every block; only the first request builds it. Likewise each coordinate set is hashed once (the
// table MinkowskiEngine keeps per coordinate map): every map that looks coordinates up in the set shares it,
// and a down-sampling build hands over the table its kernel leaves over the coarse set, where it has one.
#include <map>
#include <memory>
#include <tuple>

#include "esam/gpu/arena.h"
#include "esam/sparse/sparse_kernel_map.h"

namespace esam::sparse {

class CoordinateManager {
 public:
  explicit CoordinateManager(gpu::Context& ctx, VkDeviceSize arena_block_bytes = 32ull << 20);

  const KernelMap& submanifold(gpu::Recorder& rec, const gpu::Tensor& coords, uint32_t stride, uint32_t K,
                               uint32_t dilation = 1);
  const Downsampling& downsample(gpu::Recorder& rec, const gpu::Tensor& coords, uint32_t stride);
  const KernelMap& upsample(gpu::Recorder& rec, const gpu::Tensor& coarse_coords, const gpu::Tensor& fine_coords,
                            uint32_t fine_stride);

  // The frame's hash table over `coords` (built on first request; only records).
  const CoordHash& hash(gpu::Recorder& rec, const gpu::Tensor& coords);

  // Forgets all maps and recycles their memory. Call between frames, once the GPU work that used the
  // maps has completed.
  void reset();

  size_t maps_built() const { return built_; }
  size_t cache_hits() const { return hits_; }
  size_t hashes_built() const { return hashes_built_; }  // tables built here (not handed over by a down-sampling)
  gpu::Arena& arena() { return arena_; }

 private:
  // A coordinate set is identified by where its rows live and how many there are.
  using SetKey = std::tuple<VkBuffer, VkDeviceSize, int64_t>;
  static SetKey set_key(const gpu::Tensor& coords);
  using MapKey = std::tuple<int, SetKey, SetKey, uint32_t, uint32_t, uint32_t>;  // kind, in, out, K, dilation, stride

  gpu::Arena arena_;
  std::map<MapKey, std::unique_ptr<KernelMap>> maps_;
  std::map<MapKey, std::unique_ptr<Downsampling>> downs_;
  std::map<SetKey, CoordHash> hashes_;
  size_t built_ = 0, hits_ = 0, hashes_built_ = 0;
};

}  // namespace esam::sparse
