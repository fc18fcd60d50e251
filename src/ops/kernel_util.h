#pragma once
// Small host helpers shared by the scan, sort and segment ops (grids: ops/flat_grid.h).
#include <cstdint>

#include "esam/error.h"
#include "esam/gpu/tensor.h"

namespace esam::ops::detail {

// Whether two tensors share any byte of the same buffer.
inline bool overlaps(const gpu::Tensor& a, const gpu::Tensor& b) {
  if (a.view.buffer() != b.view.buffer() || a.bytes() == 0 || b.bytes() == 0) return false;
  return a.view.offset < b.view.offset + b.bytes() && b.view.offset < a.view.offset + a.bytes();
}

inline bool is_32bit_int(gpu::DType t) { return t == gpu::DType::u32 || t == gpu::DType::i32; }

}  // namespace esam::ops::detail
