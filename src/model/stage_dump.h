#pragma once
// Stage dumps: NumPy files of one frame's intermediate results under DIR/frame_NNNN/, with the
// names the PyTorch reference (tools/reference) writes, so the two can be compared array by array.
#include <string>

#include "esam/gpu/context.h"
#include "esam/model/frame_io.h"

namespace esam::model {

class StageDump {
 public:
  StageDump(gpu::Context& ctx, const std::string& dir, size_t frame);
  void f32(const std::string& name, const gpu::Tensor& t);     // f32 tensor as is
  void coords(const std::string& name, const gpu::Tensor& t);  // i32 [V, 4] coordinates as int32 V×3
  void instances(const FrameInstances& inst);                  // inst_masks, inst_scores, inst_boxes, inst_merge_feats
  const std::string& dir() const { return dir_; }

 private:
  gpu::Context& ctx_;
  std::string dir_;
};

}  // namespace esam::model
