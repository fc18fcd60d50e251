#pragma once
// The Res16UNet34C sparse U-Net (docs/inference.md §3.3) with configurable sizes: the encoder down to stride 16 and
// the decoder half back to stride 1, around the memory adapters (adapters.h) that replace the four
// encoder outputs b1p2 … b4p16 between the two halves.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "esam/model/weights.h"
#include "esam/sparse/conv.h"
#include "esam/sparse/coordinate_manager.h"
#include "esam/sparse/sparse_tensor.h"

namespace esam::model {

// A sparse conv with its eval-mode BatchNorm folded into the epilogue (no bias anywhere in the backbone).
struct FoldedConv {
  const gpu::Tensor* kernel = nullptr;  // [K³, Cin, Cout] or [Cin, Cout] for K = 1
  gpu::Tensor scale, shift;             // [Cout]
  uint32_t K = 1, cin = 0, cout = 0;
  // `conv_key` names the kernel parameter's module ("backbone.conv0p1s1"), `bn_key` the BatchNorm1d
  // holding weight/bias/running_* ("backbone.bn0.bn").
  static FoldedConv load(gpu::Context& ctx, const Weights& w, const std::string& conv_key, const std::string& bn_key,
                         uint32_t K);
  // out = epilogue(conv(in)) into a new [map.n_out, cout] tensor of `arena`.
  gpu::Tensor apply(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& in, const sparse::KernelMap& map,
                    bool relu, const gpu::Tensor* residual = nullptr) const;
};

// FLOP accounting: while a log is set (Model does so for one frame when asked), every FoldedConv::apply
// appends its kernel map and widths under the current stage name.
struct ConvLogEntry {
  const sparse::KernelMap* map;
  uint32_t cin, cout;
  const char* stage;
};
void set_conv_log(std::vector<ConvLogEntry>* log, const char* stage);

// The encoder's outputs: out_p1 (stride 1, the block8 skip) and the four adapter levels (raw).
struct EncoderOutput {
  sparse::SparseTensor out_p1;
  std::array<sparse::SparseTensor, 4> levels;  // strides 2, 4, 8, 16
};

class Backbone {
 public:
  Backbone(gpu::Context& ctx, const Weights& weights);
  // voxels: stride-1 coordinates with the mean normalised colour (3 channels).
  EncoderOutput encode(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm,
                       const sparse::SparseTensor& voxels) const;
  // The decoder half on the adapted levels (same coordinates as enc.levels): block8's output features on
  // the stride-1 voxels, [V, planes[7]].
  gpu::Tensor decode(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const EncoderOutput& enc,
                     const std::array<gpu::Tensor, 4>& adapted) const;

 private:
  struct BasicBlock {
    FoldedConv conv1, conv2;
    std::optional<FoldedConv> downsample;
  };
  using Stage = std::vector<BasicBlock>;
  static Stage load_stage(gpu::Context& ctx, const Weights& w, const std::string& prefix, int blocks, bool down);
  gpu::Tensor run_stage(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const Stage& stage,
                        const gpu::Tensor& coords, uint32_t stride, gpu::Tensor x) const;

  FoldedConv conv0_;
  std::array<FoldedConv, 4> down_;   // conv1p1s2 … conv4p8s2
  std::array<Stage, 4> enc_stages_;  // block1 … block4
  std::array<FoldedConv, 4> up_;     // convtr4p16s2 … convtr7p2s2
  std::array<Stage, 4> dec_stages_;  // block5 … block8
};

}  // namespace esam::model
