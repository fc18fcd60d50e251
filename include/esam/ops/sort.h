#pragma once
// Stable LSD radix sort of 32-bit keys with a 32-bit payload: 4-bit digits, one pass per digit (count
// per chunk -> exclusive scan of the digit-major counts -> scatter). Deterministic, no atomics.
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::ops {

// Sorts (key, value) pairs by key, stably, into keys_out/values_out. Only the low key_bits bits of
// each key are compared (0..32; the other bits travel with the key), so callers whose keys are all
// below 2^key_bits get a full sort in ceil(key_bits / 4) passes instead of 8.
// keys: u32; values: any 32-bit dtype (u32, i32, f32: the bits are moved). All four tensors have the
// same numel (any shape) and the outputs must not overlap each other or the inputs.
void radix_sort_u32(gpu::Recorder& rec, const gpu::Tensor& keys_in, const gpu::Tensor& values_in,
                    const gpu::Tensor& keys_out, const gpu::Tensor& values_out, uint32_t key_bits = 32);

// The same with the identity permutation as payload: indices_out[i] is the input position of the i-th
// smallest key (stable argsort), without uploading an index array.
void argsort_u32(gpu::Recorder& rec, const gpu::Tensor& keys_in, const gpu::Tensor& keys_out,
                 const gpu::Tensor& indices_out, uint32_t key_bits = 32);

}  // namespace esam::ops
