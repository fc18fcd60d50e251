#pragma once
// Internals of the SAM model shared by its encoder, decoder and driver (src/sam/*.cpp).
#include <functional>
#include <vector>
#include <string>

#include "esam/gpu/recorder.h"
#include "esam/ops/gemm.h"
#include "esam/model/weights.h"
#include "esam/sam/sam_config.h"

namespace esam::sam::detail {

// The same memory with another shape (same element count).
gpu::Tensor reshaped(const gpu::Tensor& t, gpu::Shape shape);

// Called after each stage with its name and result when dumping; runs the recorder first.
using StageHook = std::function<void(const std::string& name, const gpu::Tensor& t)>;

struct Stages {
  gpu::Recorder& rec;
  gpu::Arena& arena;  // activations (not the recorder's scratch: dumps run the recorder mid-way)
  const model::Weights& w;
  const SamConfig& cfg;
  const StageHook* hook = nullptr;
  void dump(const std::string& name, const gpu::Tensor& t) const {
    if (hook && *hook) (*hook)(name, t);
  }
  const gpu::Tensor& weight(const std::string& key) const;
  gpu::Tensor tensor(gpu::Shape shape) const { return arena.tensor(gpu::DType::f32, std::move(shape)); }
};

// y = epi(x · Wᵀ + b) over the rows of x with the weights `name`.weight / .bias: a Linear, or a 1×1 conv
// (its [out, in, 1, 1] weight read as [out, in]). y is a new [rows, out] tensor in the stage arena.
gpu::Tensor linear(const Stages& s, const gpu::Tensor& x, const std::string& name,
                   ops::Epilogue epi = ops::Epilogue::none);

// TinyViT: input f32 [S, S, 3] (channels last) → image embedding f32 [G, G, neck_dim].
gpu::Tensor tinyvit_encoder(const Stages& s, const gpu::Tensor& input_hwc);

}  // namespace esam::sam::detail

namespace esam::sam::detail {

// The decoder's inputs for a batch of prompts, built on the host: tokens [P, T, D] = the IoU token, the
// mask tokens and each prompt's sparse point embeddings (T = 1 + mask tokens + points per prompt).
std::vector<float> prompt_tokens(const model::Weights& w, const SamConfig& cfg, const std::vector<const float*>& xy,
                                 const std::vector<const int*>& labels, int points);
// SAM's dense positional encoding of the G × G embedding grid, [G·G, D] (row-major over y, x).
std::vector<float> dense_positional_encoding(const model::Weights& w, const SamConfig& cfg);

struct DecoderBatch {
  gpu::Tensor low_res;  // f32 [P, side, side, mask tokens] (mask-token innermost)
  gpu::Tensor iou;      // f32 [P, mask tokens]
};

// The decoder's work that depends on the image only, done once per image: the keys (embedding + the
// "no mask" embedding) with and without their positional encoding, and layer 0's projections of them.
struct DecoderImageSide {
  gpu::Tensor keys, keys_pe;  // [G·G, D]
  gpu::Tensor t2i_k, t2i_v;   // layer 0 token→image key and value projections
  gpu::Tensor i2t_q;          // layer 0 image→token query projection
};
DecoderImageSide decoder_image_side(const Stages& s, const gpu::Tensor& embedding, const gpu::Tensor& image_pe);

// The two-way transformer, the output upscaling and the heads for P prompts whose tokens are `tokens`
// [P·T, D], against the image side of the embedding and its positional encoding `image_pe` [G·G, D].
DecoderBatch mask_decoder(const Stages& s, const DecoderImageSide& image, const gpu::Tensor& image_pe,
                          const gpu::Tensor& tokens, uint32_t prompts, uint32_t tokens_per_prompt);

}  // namespace esam::sam::detail
