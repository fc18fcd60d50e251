#pragma once
// Sub-allocating memory arena: a few large VkBuffer blocks, bump allocation, reset as a whole.
// Used as the persistent weights arena, as the per-frame transient arena of a Recorder (reset when its
// fence has signalled) and as the staging arena where device memory is not host-visible.
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "esam/gpu/tensor.h"

namespace esam::gpu {

class Context;

enum class MemoryKind { device, staging };

struct Block {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  VkDeviceSize used = 0;
  VkDeviceSize allocated = 0;  // bytes of the VkDeviceMemory (the buffer's requirement, ≥ size)
  void* mapped = nullptr;
  bool coherent = true;
  // (offset, range, format) -> view; created on demand, destroyed at reset/destruction.
  std::map<std::tuple<VkDeviceSize, VkDeviceSize, int>, VkBufferView> texel_views;
};

class Arena {
 public:
  Arena(Context& ctx, std::string name, MemoryKind kind, VkDeviceSize block_bytes = 64ull << 20);
  ~Arena();
  Arena(const Arena&) = delete;
  Arena& operator=(const Arena&) = delete;

  BufferView allocate(VkDeviceSize bytes);
  Tensor tensor(DType dtype, Shape shape);

  // Forgets every allocation (keeps the blocks for reuse). Views handed out before are invalid after.
  void reset();

  VkDeviceSize bytes_in_use() const;
  VkDeviceSize bytes_reserved() const;
  VkDeviceSize peak_bytes() const { return peak_; }
  size_t block_count() const { return blocks_.size(); }
  const std::string& name() const { return name_; }
  Context& context() const { return ctx_; }

  // A texel-buffer view of `view` (cached until reset). Throws if the range exceeds maxTexelBufferElements.
  static VkBufferView texel_view(Context& ctx, const BufferView& view, VkFormat format, uint32_t texel_bytes);

 private:
  Block& new_block(VkDeviceSize bytes);
  void destroy_block(Block& b);

  Context& ctx_;
  std::string name_;
  MemoryKind kind_;
  VkDeviceSize block_bytes_;
  VkDeviceSize alignment_;
  std::vector<std::unique_ptr<Block>> blocks_;
  size_t current_ = 0;
  VkDeviceSize peak_ = 0;
};

}  // namespace esam::gpu
