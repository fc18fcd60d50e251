// Res16UNet34C on the sparse engine. BasicBlock: y = ReLU(BN(conv3(x))); out = ReLU(BN(conv3(y)) + shortcut)
// with shortcut = x or BN(conv1×1(x)) when the channel count changes; the residual add and both ReLUs are
// fused into the convolutions' epilogues.
#include "esam/model/backbone.h"

#include "esam/error.h"
#include "esam/sparse/sparse_ops.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

namespace {
thread_local std::vector<ConvLogEntry>* conv_log = nullptr;
thread_local const char* conv_stage = "";
}  // namespace

void set_conv_log(std::vector<ConvLogEntry>* log, const char* stage) {
  conv_log = log;
  conv_stage = stage;
}

FoldedConv FoldedConv::load(gpu::Context& ctx, const Weights& w, const std::string& conv_key, const std::string& bn_key,
                            uint32_t K) {
  FoldedConv c;
  c.K = K;
  const HostTensor& k = w.host(conv_key + ".kernel");
  require(k.shape.size() == (K == 1 ? 2u : 3u), "model weights", conv_key + ".kernel has the wrong rank");
  c.cin = uint32_t(k.shape[k.shape.size() - 2]);
  c.cout = uint32_t(k.shape.back());
  c.kernel = &w.device(ctx, conv_key + ".kernel");
  std::vector<int64_t> s{c.cout};
  auto bn = sparse::fold_batchnorm(w.host(bn_key + ".weight", s).data, w.host(bn_key + ".bias", s).data,
                                   w.host(bn_key + ".running_mean", s).data, w.host(bn_key + ".running_var", s).data);
  c.scale = w.device_derived(ctx, bn_key + "#scale", s, bn.scale);
  c.shift = w.device_derived(ctx, bn_key + "#shift", s, bn.shift);
  return c;
}

Tensor FoldedConv::apply(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& in, const sparse::KernelMap& map,
                         bool relu, const Tensor* residual) const {
  Tensor out = arena.tensor(DType::f32, {int64_t(map.n_out), int64_t(cout)});
  sparse::ConvEpilogue epi;
  epi.scale = &scale;
  epi.shift = &shift;
  epi.residual = residual;
  epi.relu = relu;
  sparse::sparse_conv(rec, in, map, *kernel, out, epi);
  if (conv_log) conv_log->push_back({&map, cin, cout, conv_stage});
  return out;
}

Backbone::Stage Backbone::load_stage(gpu::Context& ctx, const Weights& w, const std::string& prefix, int blocks,
                                     bool down) {
  Stage st;
  for (int b = 0; b < blocks; ++b) {
    std::string p = prefix + "." + std::to_string(b);
    BasicBlock blk;
    blk.conv1 = FoldedConv::load(ctx, w, p + ".conv1", p + ".norm1.bn", 3);
    blk.conv2 = FoldedConv::load(ctx, w, p + ".conv2", p + ".norm2.bn", 3);
    if (b == 0 && down) blk.downsample = FoldedConv::load(ctx, w, p + ".downsample.0", p + ".downsample.1.bn", 1);
    st.push_back(std::move(blk));
  }
  return st;
}

Backbone::Backbone(gpu::Context& ctx, const Weights& w) {
  const ModelConfig& c = w.config();
  const std::string bb = "backbone.";
  conv0_ = FoldedConv::load(ctx, w, bb + "conv0p1s1", bb + "bn0.bn", uint32_t(c.conv0_kernel));
  int32_t enc_in[4] = {c.init_dim, c.planes[0], c.planes[1], c.planes[2]};
  for (int s = 0; s < 4; ++s) {
    std::string conv = "conv" + std::to_string(s + 1) + "p" + std::to_string(1 << s) + "s2";
    down_[size_t(s)] = FoldedConv::load(ctx, w, bb + conv, bb + "bn" + std::to_string(s + 1) + ".bn", 2);
    enc_stages_[size_t(s)] =
        load_stage(ctx, w, bb + "block" + std::to_string(s + 1), c.layers[size_t(s)], enc_in[s] != c.planes[size_t(s)]);
  }
  int32_t skip[4] = {c.planes[2], c.planes[1], c.planes[0], c.init_dim};
  for (int s = 0; s < 4; ++s) {
    std::string tr = "convtr" + std::to_string(s + 4) + "p" + std::to_string(16 >> s) + "s2";
    up_[size_t(s)] = FoldedConv::load(ctx, w, bb + tr, bb + "bntr" + std::to_string(s + 4) + ".bn", 2);
    dec_stages_[size_t(s)] = load_stage(ctx, w, bb + "block" + std::to_string(s + 5), c.layers[size_t(4 + s)],
                                        skip[s] != 0);  // the concatenated input always differs in width
  }
}

Tensor Backbone::run_stage(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const Stage& stage,
                           const Tensor& coords, uint32_t stride, Tensor x) const {
  const sparse::KernelMap& map3 = cm.submanifold(rec, coords, stride, 3);
  for (const BasicBlock& b : stage) {
    Tensor shortcut = x;
    if (b.downsample) shortcut = b.downsample->apply(rec, arena, x, cm.submanifold(rec, coords, stride, 1), false);
    Tensor y = b.conv1.apply(rec, arena, x, map3, true);
    x = b.conv2.apply(rec, arena, y, map3, true, &shortcut);
  }
  return x;
}

EncoderOutput Backbone::encode(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm,
                               const sparse::SparseTensor& voxels) const {
  require(voxels.stride == 1 && voxels.channels() == conv0_.cin, "Backbone::encode",
          "expects stride-1 voxels with " + std::to_string(conv0_.cin) + " channels");
  EncoderOutput out;
  out.out_p1.coords = voxels.coords;
  out.out_p1.stride = 1;
  out.out_p1.feats = conv0_.apply(rec, arena, voxels.feats, cm.submanifold(rec, voxels.coords, 1, conv0_.K), true);
  const sparse::SparseTensor* prev = &out.out_p1;
  for (size_t s = 0; s < 4; ++s) {
    const sparse::Downsampling& ds = cm.downsample(rec, prev->coords, prev->stride);
    Tensor x = down_[s].apply(rec, arena, prev->feats, ds.map, true);
    sparse::SparseTensor& level = out.levels[s];
    level.coords = ds.coords;
    level.stride = ds.stride;
    level.feats = run_stage(rec, arena, cm, enc_stages_[s], ds.coords, ds.stride, x);
    prev = &level;
  }
  return out;
}

Tensor Backbone::decode(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const EncoderOutput& enc,
                        const std::array<Tensor, 4>& adapted) const {
  Tensor x = adapted[3];
  for (size_t s = 0; s < 4; ++s) {
    // Transposed conv from level 3 − s onto the encoder's finer coordinate set, then [up | skip].
    const sparse::SparseTensor& coarse = enc.levels[3 - s];
    const sparse::SparseTensor& fine = s < 3 ? enc.levels[2 - s] : enc.out_p1;
    const Tensor& skip = s < 3 ? adapted[2 - s] : enc.out_p1.feats;
    const sparse::KernelMap& up = cm.upsample(rec, coarse.coords, fine.coords, fine.stride);
    Tensor u = up_[s].apply(rec, arena, x, up, true);
    Tensor cat = sparse::concat_channels(rec, arena, u, skip);
    x = run_stage(rec, arena, cm, dec_stages_[s], fine.coords, fine.stride, cat);
  }
  return x;
}

}  // namespace esam::model
