#pragma once
// The four memory-based adapters (docs/inference.md §3.4) with their cross-frame state: per level a sparse memory of
// the scene's features at that level's stride, grown by channel-wise max over the frames.
#include <array>
#include <memory>

#include "esam/model/backbone.h"

namespace esam::model {

class MemoryAdapters {
 public:
  MemoryAdapters(gpu::Context& ctx, const Weights& weights);
  ~MemoryAdapters();

  // Adapted features of the four levels on exactly the levels' own coordinates. Updates the memory:
  // the first frame after reset() stores the *adapted* features (the official code's list aliasing),
  // later frames store union-max(raw current, memory). Submits and waits (the memory's size is data
  // dependent).
  std::array<gpu::Tensor, 4> apply(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm,
                                   const EncoderOutput& enc);
  // Forgets the memory (start of a scene; or every frame in the stream demo's mode).
  void reset();
  bool empty() const { return !has_memory_; }
  // Voxels held per level (for progress reports and tests).
  std::array<uint32_t, 4> memory_sizes() const;
  // The stored memory of a level (valid until the next apply/reset).
  const sparse::SparseTensor& memory(int level) const { return memory_[size_t(level)]; }

 private:
  struct Level {
    FoldedConv d1, d3, convert;
    uint32_t channels = 0;
  };
  gpu::Tensor adapt(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const Level& level,
                    const sparse::SparseTensor& context, const sparse::SparseTensor& current) const;

  gpu::Context& ctx_;
  std::array<Level, 4> levels_;
  float scale_ = 2.5f;
  // The memory lives in one of two arenas: a frame's new memory is built in the other one, which then
  // becomes current (the old one is recycled once the GPU is done with it).
  std::unique_ptr<gpu::Arena> arenas_[2];
  int current_arena_ = 0;
  std::array<sparse::SparseTensor, 4> memory_;
  bool has_memory_ = false;
};

}  // namespace esam::model
