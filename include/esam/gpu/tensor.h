#pragma once
// A tensor is a dtype, a row-major shape and a view into an arena block. It owns no memory: the arena
// that allocated it does (sub-allocation from large blocks, never one VkDeviceMemory per tensor).
#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace esam::gpu {

enum class DType : uint8_t { f32, i32, u32, u8, f16 };

size_t dtype_size(DType t);
const char* dtype_name(DType t);

struct Block;  // one VkBuffer + VkDeviceMemory owned by an Arena

// A byte range of an arena block.
struct BufferView {
  Block* block = nullptr;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;  // bytes that belong to the view (allocation is padded to 16 bytes)

  VkBuffer buffer() const;
  void* mapped() const;  // host pointer when the block is host-visible, else nullptr
  bool valid() const { return block != nullptr; }
};

using Shape = std::vector<int64_t>;

struct Tensor {
  DType dtype = DType::f32;
  Shape shape;
  BufferView view;

  int64_t numel() const;
  size_t bytes() const { return size_t(numel()) * dtype_size(dtype); }
  int64_t dim(int i) const;  // negative i counts from the back
  int64_t rows() const;      // product of all but the last dim (1 for rank 0/1)
  int64_t cols() const;      // last dim (numel for rank 1, 1 for rank 0)
  bool empty() const { return numel() == 0; }
  std::string describe() const;  // "f32[20000, 64]"
};

std::string shape_str(const Shape& s);

}  // namespace esam::gpu
