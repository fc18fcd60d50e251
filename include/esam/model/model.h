#pragma once
// The per-frame ESAM network (docs/inference.md §2.3–§7.1): voxelise → sparse U-Net encoder → memory adapters →
// decoder half → slice to points → geometric-aware pooling → query decoder → post-processing → merge
// head. The adapters' memory persists across forward() calls until reset() (a new scene).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "esam/gpu/context.h"
#include "esam/model/frame_io.h"
#include "esam/model/weights.h"

namespace esam::model {

struct ConvRecord {
  std::string stage;   // "backbone" or "adapters"
  uint64_t pairs = 0;  // existing (output, input) pairs of the kernel map
  uint32_t cin = 0, cout = 0;
};

// Sizes of the last frame (filled by Model::forward; pair counts only when ModelOptions::count_flops).
struct FrameStats {
  int64_t points = 0, superpoints = 0, kept_candidates = 0, instances = 0;
  int64_t voxels[5] = {0, 0, 0, 0, 0};  // strides 1, 2, 4, 8, 16
  std::vector<ConvRecord> convs;
};

// Wall-clock milliseconds of one forward(), GPU work included (each stage ends with a wait).
struct StageTimes {
  double upload = 0, voxelize = 0, backbone = 0, adapters = 0, pooling = 0, decoder = 0, postprocess = 0;
  double total() const { return upload + voxelize + backbone + adapters + pooling + decoder + postprocess; }
};
inline constexpr std::array<const char*, 7> kStageNames{"upload",  "voxelize", "backbone",   "adapters",
                                                        "pooling", "decoder",  "postprocess"};

struct ModelOptions {
  bool reset_memory_every_frame = false;  // the stream demo's behaviour (docs/inference.md §3.4 caveat)
  std::string dump_dir;                   // non-empty: write the stage dumps of every frame there
  bool count_flops = false;               // count the sparse convs' pairs (downloads the kernel maps)
};

class Model {
 public:
  // Validates the weights against the layout of their config (one error listing every bad key).
  Model(gpu::Context& ctx, Weights weights, ModelOptions options = {});
  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  // One frame. Throws esam::Error on bad input (sizes, non-finite coordinates, superpoint ids that are
  // not contiguous 0..M−1). An empty frame (no points) yields no instances and leaves the memory as is.
  FrameInstances forward(const FrameInput& frame);
  void reset();  // forget the adapters' memory (start of a new scene)

  const ModelConfig& config() const { return weights_.config(); }
  const Weights& weights() const { return weights_; }
  const StageTimes& last_times() const { return times_; }
  const FrameStats& last_stats() const { return stats_; }
  void set_count_flops(bool on) { options_.count_flops = on; }
  size_t frames_seen() const { return frame_index_; }
  // Device memory held by the model (weights, frame arenas, adapter memory), bytes reserved.
  uint64_t device_bytes_reserved() const;
  uint64_t device_bytes_peak() const;

 private:
  struct Impl;
  gpu::Context& ctx_;
  Weights weights_;
  ModelOptions options_;
  std::unique_ptr<Impl> impl_;
  StageTimes times_;
  FrameStats stats_;
  size_t frame_index_ = 0;
};

}  // namespace esam::model
