// Arena: bump sub-allocation from large VkBuffer blocks; texel-buffer views created on demand.
#include "esam/gpu/arena.h"

#include <algorithm>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "gpu/vk_check.h"

namespace esam::gpu {

static constexpr VkBufferUsageFlags kUsage =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT |
    VK_BUFFER_USAGE_STORAGE_TEXEL_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT |
    VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT;

Arena::Arena(Context& ctx, std::string name, MemoryKind kind, VkDeviceSize block_bytes)
    : ctx_(ctx), name_(std::move(name)), kind_(kind), block_bytes_(block_bytes) {
  const DeviceCaps& c = ctx.caps();
  // One alignment that satisfies storage and texel views of every format we use (and vec4 loads).
  alignment_ = std::max<VkDeviceSize>({256, c.min_storage_offset_alignment, c.min_texel_offset_alignment});
}

Arena::~Arena() {
  for (auto& b : blocks_) destroy_block(*b);
}

void Arena::destroy_block(Block& b) {
  VkDevice d = ctx_.device();
  for (auto& [key, v] : b.texel_views) vkDestroyBufferView(d, v, nullptr);
  b.texel_views.clear();
  if (b.buffer) vkDestroyBuffer(d, b.buffer, nullptr);
  if (b.memory) vkFreeMemory(d, b.memory, nullptr), ctx_.note_device_memory(-int64_t(b.allocated));
  b.buffer = VK_NULL_HANDLE;
  b.memory = VK_NULL_HANDLE;
}

Block& Arena::new_block(VkDeviceSize bytes) {
  const DeviceCaps& c = ctx_.caps();
  if (c.max_allocation_size && bytes > c.max_allocation_size)
    fail("arena '" + name_ + "'", "a single allocation of " + std::to_string(bytes >> 20) +
                                      " MiB exceeds the device's " + "maxMemoryAllocationSize of " +
                                      std::to_string(c.max_allocation_size >> 20) +
                                      " MiB; the scene or model is too large for " + c.name);
  if (const uint64_t limit = ctx_.device_memory_limit(); limit && ctx_.device_bytes_allocated() + bytes > limit)
    fail("arena '" + name_ + "'",
         "allocating " + std::to_string(bytes >> 20) + " MiB more would bring the device " + "memory in use to " +
             std::to_string((ctx_.device_bytes_allocated() + bytes) >> 20) + " MiB, over the " +
             std::to_string(limit >> 20) + " MiB " + c.name +
             " can hold for ESAM-VK; the frame or model is too large for it (use fewer --points)");
  auto b = std::make_unique<Block>();
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = bytes;
  bi.usage = kUsage;
  bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  const std::string what = "allocating a " + std::to_string(bytes >> 20) + " MiB block for arena '" + name_ + "'";
  ESAM_VK_CHECK_CTX(vkCreateBuffer(ctx_.device(), &bi, nullptr, &b->buffer), what);
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(ctx_.device(), b->buffer, &req);
  bool host_visible = false;
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = ctx_.memory_type(req.memoryTypeBits, kind_, &host_visible, &b->coherent);
  VkResult r = vkAllocateMemory(ctx_.device(), &ai, nullptr, &b->memory);
  if (r != VK_SUCCESS) {
    vkDestroyBuffer(ctx_.device(), b->buffer, nullptr);
    ESAM_VK_CHECK_CTX(r, what);
  }
  b->allocated = req.size;
  ctx_.note_device_memory(int64_t(req.size));
  ESAM_VK_CHECK_CTX(vkBindBufferMemory(ctx_.device(), b->buffer, b->memory, 0), what);
  if (host_visible) ESAM_VK_CHECK_CTX(vkMapMemory(ctx_.device(), b->memory, 0, VK_WHOLE_SIZE, 0, &b->mapped), what);
  b->size = bytes;
  blocks_.push_back(std::move(b));
  return *blocks_.back();
}

BufferView Arena::allocate(VkDeviceSize bytes) {
  // Pad to 16 bytes so RGBA32 texel views can cover every element.
  const VkDeviceSize padded = std::max<VkDeviceSize>(16, (bytes + 15) & ~VkDeviceSize(15));
  for (; current_ < blocks_.size(); ++current_) {
    Block& b = *blocks_[current_];
    VkDeviceSize off = (b.used + alignment_ - 1) / alignment_ * alignment_;
    if (off + padded <= b.size) {
      b.used = off + padded;
      peak_ = std::max(peak_, bytes_in_use());
      return BufferView{&b, off, bytes};
    }
  }
  Block& b = new_block(std::max(block_bytes_, (padded + alignment_ - 1) / alignment_ * alignment_));
  current_ = blocks_.size() - 1;
  b.used = padded;
  peak_ = std::max(peak_, bytes_in_use());
  return BufferView{&b, 0, bytes};
}

Tensor Arena::tensor(DType dtype, Shape shape) {
  for (int64_t d : shape) require(d >= 0, "Arena::tensor", "negative dimension in shape " + shape_str(shape));
  Tensor t;
  t.dtype = dtype;
  t.shape = std::move(shape);
  t.view = allocate(t.bytes());
  return t;
}

void Arena::reset() {
  for (auto& b : blocks_) {
    for (auto& [key, v] : b->texel_views) vkDestroyBufferView(ctx_.device(), v, nullptr);
    b->texel_views.clear();
    b->used = 0;
  }
  current_ = 0;
}

VkDeviceSize Arena::bytes_in_use() const {
  VkDeviceSize s = 0;
  for (auto& b : blocks_) s += b->used;
  return s;
}

VkDeviceSize Arena::bytes_reserved() const {
  VkDeviceSize s = 0;
  for (auto& b : blocks_) s += b->size;
  return s;
}

VkBufferView Arena::texel_view(Context& ctx_, const BufferView& view, VkFormat format, uint32_t texel_bytes) {
  const VkDeviceSize texels = std::max<VkDeviceSize>(1, (view.size + texel_bytes - 1) / texel_bytes);
  const uint64_t limit = ctx_.caps().max_texel_buffer_elements;
  if (texels > limit)
    fail("texel view", std::to_string(texels) + " texels exceed maxTexelBufferElements (" + std::to_string(limit) +
                           ") of " + ctx_.caps().name + "; split the tensor");
  auto key = std::make_tuple(view.offset, texels * texel_bytes, int(format));
  auto it = view.block->texel_views.find(key);
  if (it != view.block->texel_views.end()) return it->second;
  VkBufferViewCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  ci.buffer = view.block->buffer;
  ci.format = format;
  ci.offset = view.offset;
  ci.range = texels * texel_bytes;
  VkBufferView v;
  ESAM_VK_CHECK_CTX(vkCreateBufferView(ctx_.device(), &ci, nullptr, &v), "creating a texel view");
  view.block->texel_views.emplace(key, v);
  return v;
}

}  // namespace esam::gpu
