#pragma once
// SAM on the ESAM-VK runtime: MobileSAM's TinyViT image encoder and SAM's prompt encoder + mask decoder,
// run as GLSL compute dispatches. One image is encoded once; any number of point prompts are then
// decoded against its embedding in batches, each prompt giving all four mask outputs (token 0, the
// single-mask output, and the three multimask outputs) with their predicted IoUs.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "esam/gpu/context.h"
#include "esam/gpu/recorder.h"
#include "esam/model/weights.h"
#include "esam/sam/sam_config.h"

namespace esam::sam {

// A prompt: points in the model's input frame (pixels of the resized img_size × img_size image, i.e.
// original coordinates × scale) with SAM's labels: 1 foreground, 0 background, 2 / 3 box corners,
// −1 padding. A single click is {(x, y), 1} plus the padding point {(0, 0), −1}, as SAM's predictor does.
struct PointPrompt {
  std::vector<float> xy;    // 2 per point
  std::vector<int> labels;  // 1 per point
};

struct DecodeOutputs {
  int prompts = 0, outputs = 0, side = 0;  // outputs = mask tokens (4); side = low-res mask side
  std::vector<float> logits;               // [prompts, outputs, side, side]
  std::vector<float> iou;                  // [prompts, outputs]
};

struct SamOptions {
  // Prompts per dispatch sequence (device memory grows ~40 MB per prompt at SAM size); capped where a
  // batch's largest tensor would exceed the device's storage-buffer range (16 at SAM size on 128 MiB).
  int decoder_batch = 16;
  std::string dump_dir;  // non-empty: write every stage's activations there as .npy (parity checks)
};

struct SamTimes {
  double encoder_ms = 0, decoder_ms = 0;
  int decoded_prompts = 0;
  int batch = 0;  // prompts per batch the last decode() ran (decoder_batch, or less where capped)
};

class SamModel {
 public:
  // Reads and validates a SAM weights file (format "esam-vk-sam": every expected tensor present with its
  // shape, no unknown tensor). Throws esam::Error naming the file and the offending key.
  static model::Weights load_weights(const std::string& path);
  SamModel(gpu::Context& ctx, model::Weights weights, SamOptions options = {});
  ~SamModel();
  SamModel(const SamModel&) = delete;
  SamModel& operator=(const SamModel&) = delete;

  const SamConfig& config() const { return config_; }
  const SamOptions& options() const { return options_; }
  SamOptions& options() { return options_; }

  // Encodes one preprocessed image, float32 CHW [3, S, S] (S = img_size; see preprocess in host/sam).
  // Keeps the embedding for decode(). Throws on a wrong size or non-finite values.
  void encode(const std::vector<float>& input_chw);
  bool has_embedding() const;
  // The image embedding [256, G, G] (CHW, as SAM returns it) of the last encode().
  std::vector<float> image_embedding() const;

  // Decodes prompts against the last embedding (all prompts must have the same number of points).
  DecodeOutputs decode(const std::vector<PointPrompt>& prompts);

  const SamTimes& last_times() const { return times_; }
  uint64_t device_bytes_peak() const;
  // Multiply-adds ×2 of one encode and of one decoded prompt with `points` points.
  double encoder_flops() const;
  double decoder_flops_per_prompt(int points = 2) const;

 private:
  const gpu::Tensor& image_pe() const;  // SAM's dense positional encoding of the grid (uploaded once)
  struct Impl;
  gpu::Context& ctx_;
  model::Weights weights_;
  SamConfig config_;
  SamOptions options_;
  std::unique_ptr<Impl> impl_;
  SamTimes times_;
};

// The tensor names and shapes a weights file of this architecture must hold (for validation and tools).
std::map<std::string, std::vector<int64_t>> expected_sam_tensors(const SamConfig& config);

}  // namespace esam::sam
