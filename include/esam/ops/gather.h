#pragma once
// Row gather and scatter along dim 0 with an i32 index. `src` and `out` are f32 with equal trailing
// dims (a "row" is everything after dim 0); idx is i32 with n elements (any shape).
#include "esam/gpu/recorder.h"

namespace esam::ops {

// out[i, ...] = src[idx[i], ...] for out [n, ...]; idx[i] < 0 or >= src.dim(0) gives a zero row
// ("features at a coordinate set, zero where absent").
void gather_rows(gpu::Recorder& rec, const gpu::Tensor& src, const gpu::Tensor& idx, const gpu::Tensor& out);

// out[idx[i], ...] = src[i, ...] for src [n, ...]; idx[i] < 0 or >= out.dim(0) is skipped. The other
// rows of out keep their contents. The valid indices must be unique: with duplicates the row written is
// unspecified (and may mix elements of the competing source rows). out must not overlap src.
void scatter_rows(gpu::Recorder& rec, const gpu::Tensor& src, const gpu::Tensor& idx, const gpu::Tensor& out);

}  // namespace esam::ops
