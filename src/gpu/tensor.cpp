#include "esam/gpu/tensor.h"

#include "esam/error.h"
#include "esam/gpu/arena.h"

namespace esam::gpu {

size_t dtype_size(DType t) {
  switch (t) {
    case DType::f32:
    case DType::i32:
    case DType::u32:
      return 4;
    case DType::f16:
      return 2;
    case DType::u8:
      return 1;
  }
  return 0;
}

const char* dtype_name(DType t) {
  switch (t) {
    case DType::f32:
      return "f32";
    case DType::i32:
      return "i32";
    case DType::u32:
      return "u32";
    case DType::f16:
      return "f16";
    case DType::u8:
      return "u8";
  }
  return "?";
}

VkBuffer BufferView::buffer() const { return block ? block->buffer : VK_NULL_HANDLE; }
void* BufferView::mapped() const {
  return block && block->mapped ? static_cast<char*>(block->mapped) + offset : nullptr;
}

int64_t Tensor::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

int64_t Tensor::dim(int i) const {
  int r = int(shape.size());
  int j = i < 0 ? r + i : i;
  require(j >= 0 && j < r, "Tensor::dim", "dim " + std::to_string(i) + " out of range for " + describe());
  return shape[size_t(j)];
}

int64_t Tensor::rows() const {
  if (shape.size() <= 1) return 1;
  int64_t n = 1;
  for (size_t i = 0; i + 1 < shape.size(); ++i) n *= shape[i];
  return n;
}

int64_t Tensor::cols() const { return shape.empty() ? 1 : shape.back(); }

std::string shape_str(const Shape& s) {
  std::string r = "[";
  for (size_t i = 0; i < s.size(); ++i) r += (i ? ", " : "") + std::to_string(s[i]);
  return r + "]";
}

std::string Tensor::describe() const { return std::string(dtype_name(dtype)) + shape_str(shape); }

}  // namespace esam::gpu
