#pragma once
// Reductions over the last dim of an f32 tensor [..., C] (rows = product of the leading dims).
#include "esam/gpu/recorder.h"

namespace esam::ops {

enum class RowReduce : uint32_t { sum = 0, max = 1, argmax = 2 };

// out[r] = reduce(x[r, :]); out has `rows` elements (any shape): f32 for sum and max, u32 for argmax.
//   sum     float sum in a fixed order (deterministic); a row with C = 0 sums to 0; NaN/inf propagate
//   max     a row containing NaN gives NaN (like torch.max); needs C > 0
//   argmax  first index of the maximum; NaN counts as larger than every number, so the first NaN wins
//           (like torch.argmax); needs C > 0
void reduce_rows(gpu::Recorder& rec, RowReduce op, const gpu::Tensor& x, const gpu::Tensor& out);

}  // namespace esam::ops
