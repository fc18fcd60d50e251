#pragma once
// Adds a tensor repeated over leading blocks: out[i] = a[i] + b[i mod b.numel()] (f32). Serves
// positional encodings added to every prompt's tokens, and per-channel embeddings added to every pixel.
#include "esam/gpu/recorder.h"

namespace esam::ops {

// a and out have the same shape; a.numel() must be a multiple of b.numel(); out may be a itself.
void add_broadcast(gpu::Recorder& rec, const gpu::Tensor& a, const gpu::Tensor& b, const gpu::Tensor& out);

}  // namespace esam::ops
