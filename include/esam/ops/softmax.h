#pragma once
// Numerically stable softmax over the last dim of an f32 tensor [..., C].
#include "esam/gpu/recorder.h"

namespace esam::ops {

// out[r, :] = softmax(x[r, :]) with the row maximum subtracted first; out has the shape of x and may be
// x itself (in place). mask (optional): u8 with the shape of x, nonzero = masked, i.e. a −∞ logit: a
// masked entry gets probability 0 and is left out of the max and the sum.
// A fully masked row (more precisely: a row whose unmasked maximum is −∞) gives all zeros, not NaN;
// attention callers that need another rule for such rows apply it themselves.
// A NaN logit in an unmasked entry makes every unmasked entry of its row NaN (masked entries stay 0).
void softmax_rows(gpu::Recorder& rec, const gpu::Tensor& x, const gpu::Tensor* mask, const gpu::Tensor& out);

}  // namespace esam::ops
