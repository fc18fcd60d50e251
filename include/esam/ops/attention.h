#pragma once
// Batched multi-head scaled dot-product attention over strided rows, with an optional additive bias:
//   out[b, i, h, :] = Σ_j softmax_j(scale · q[b, i, h]·k[b, j, h] + bias[h, i, j]) · v[b, j, h, :]
// One op serves TinyViT's window attention (b = window, packed q|k|v per head, a learned bias table)
// and SAM's two-way transformer (b = prompt; keys shared by every prompt with a zero batch stride).
#include "esam/gpu/recorder.h"

namespace esam::ops {

// Element offsets into a tensor: row (b, i) head h starts at off + b·batch_stride + i·row_stride + h·head_stride.
struct AttentionOperand {
  const gpu::Tensor* tensor = nullptr;
  uint32_t off = 0, batch_stride = 0, row_stride = 0, head_stride = 0;
};

struct AttentionArgs {
  uint32_t batch = 1, heads = 1;
  uint32_t queries = 0, keys = 0;     // rows of q (and out) and of k and v, per batch
  uint32_t head_dim = 0;              // <= 64
  float scale = 1.f;                  // usually 1 / sqrt(head_dim)
  const gpu::Tensor* bias = nullptr;  // [heads, queries, keys] f32 or null; the same for every batch
};

// q, k, v, out: f32; out is written at its operand's offsets (head_dim values per (b, i, h)).
// Every addressed element must lie inside its tensor (checked); out must not overlap q, k, v or bias.
// keys must be >= 1 when there is work; on CPU drivers (DeviceCaps::loop_budget) keys < ~58000. Elements of
// out that no (b, i, h, d) addresses are left untouched. Offsets and strides that are all multiples of 4
// (with head_dim % 4 == 0 and 16-byte aligned tensors) take the RGBA32F texel path; others work too, slower.
void attention(gpu::Recorder& rec, const AttentionOperand& q, const AttentionOperand& k, const AttentionOperand& v,
               const AttentionOperand& out, const AttentionArgs& args);

}  // namespace esam::ops
