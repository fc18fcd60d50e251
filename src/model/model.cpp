// The per-frame network: one Recorder, a frame arena recycled at the start of every frame, a coordinate
// manager for the frame's kernel maps, and the adapters' memory that outlives frames.
#include "esam/model/model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "esam/error.h"
#include "esam/gpu/recorder.h"
#include "esam/model/adapters.h"
#include "esam/model/backbone.h"
#include "model/layout.h"
#include "esam/model/pooling.h"
#include "esam/model/postprocess.h"
#include "esam/model/query_decoder.h"
#include "esam/sparse/sparse_ops.h"
#include "esam/sparse/sparse_voxelize.h"
#include "model/stage_dump.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;
using Clock = std::chrono::steady_clock;

struct Model::Impl {
  Impl(gpu::Context& ctx, const Weights& w)
      : rec(ctx), frame(ctx, "model frame", gpu::MemoryKind::device, 64ull << 20), cm(ctx), backbone(ctx, w) {
    if (w.config().memory) adapters = std::make_unique<MemoryAdapters>(ctx, w);
  }
  gpu::Recorder rec;
  gpu::Arena frame;
  sparse::CoordinateManager cm;
  Backbone backbone;
  std::unique_ptr<MemoryAdapters> adapters;
};

Model::Model(gpu::Context& ctx, Weights weights, ModelOptions options)
    : ctx_(ctx), weights_(std::move(weights)), options_(std::move(options)) {
  validate_layout(weights_);
  impl_ = std::make_unique<Impl>(ctx_, weights_);
}

Model::~Model() = default;

void Model::reset() {
  if (impl_->adapters) impl_->adapters->reset();
}

uint64_t Model::device_bytes_reserved() const {
  return weights_.device_bytes_reserved() + impl_->frame.bytes_reserved() + impl_->cm.arena().bytes_reserved() +
         impl_->rec.scratch_arena().bytes_reserved();
}
uint64_t Model::device_bytes_peak() const {
  return weights_.device_bytes_reserved() + impl_->frame.peak_bytes() + impl_->cm.arena().peak_bytes() +
         impl_->rec.scratch_arena().peak_bytes();
}

namespace {

void check_frame(const FrameInput& f) {
  const size_t n = f.num_points();
  require(f.xyz.size() == 3 * n && f.rgb.size() == 3 * n, "Model::forward",
          "xyz and rgb must hold 3 values per point (" + std::to_string(n) + " points from the superpoint ids; got " +
              std::to_string(f.xyz.size()) + " xyz and " + std::to_string(f.rgb.size()) + " rgb values)");
  for (size_t i = 0; i < 3 * n; ++i) {
    require(std::isfinite(f.xyz[i]), "Model::forward",
            "point " + std::to_string(i / 3) + " has a non-finite coordinate (NaN pose or depth?)");
    require(std::isfinite(f.rgb[i]), "Model::forward", "point " + std::to_string(i / 3) + " has a non-finite colour");
  }
  check_superpoints(f.superpoints, f.num_superpoints, "frame superpoints");
}

}  // namespace

FrameInstances Model::forward(const FrameInput& in) {
  const ModelConfig& cfg = weights_.config();
  ++frame_index_;
  times_ = {};
  stats_ = {};
  stats_.points = int64_t(in.num_points());
  stats_.superpoints = in.num_superpoints;
  if (in.num_points() == 0) {
    require(in.xyz.empty() && in.rgb.empty(), "Model::forward", "xyz/rgb given without superpoint ids");
    FrameInstances none;
    none.merge_dim = cfg.merge_head ? cfg.merge_dim : 0;
    none.query_dim = cfg.d_model;
    return none;
  }
  check_frame(in);
  if (options_.reset_memory_every_frame) reset();
  Impl& m = *impl_;
  auto& rec = m.rec;
  auto t0 = Clock::now();
  auto lap = [&](double& slot) {
    rec.run();
    auto t = Clock::now();
    slot = std::chrono::duration<double, std::milli>(t - t0).count();
    t0 = t;
  };
  m.frame.reset();
  m.cm.reset();
  const int64_t n = int64_t(in.num_points());
  Tensor xyz = m.frame.tensor(DType::f32, {n, 3});
  Tensor rgb = m.frame.tensor(DType::f32, {n, 3});
  Tensor sp = m.frame.tensor(DType::i32, {n});
  ctx_.upload(xyz, in.xyz.data(), in.xyz.size() * 4);
  ctx_.upload(rgb, in.rgb.data(), in.rgb.size() * 4);
  ctx_.upload(sp, in.superpoints.data(), in.superpoints.size() * 4);
  lap(times_.upload);

  std::vector<ConvLogEntry> conv_log;
  if (options_.count_flops) set_conv_log(&conv_log, "backbone");
  struct LogGuard {
    ~LogGuard() { set_conv_log(nullptr, ""); }
  } log_guard;
  sparse::Voxelization vox = sparse::voxelize(rec, m.frame, xyz, rgb, cfg.voxel_size);
  lap(times_.voxelize);
  EncoderOutput enc = m.backbone.encode(rec, m.frame, m.cm, vox.voxels);
  double enc_ms = 0;  // the backbone's two halves run either side of the adapters
  lap(enc_ms);
  std::array<Tensor, 4> adapted;
  if (options_.count_flops) set_conv_log(&conv_log, "adapters");
  if (m.adapters)
    adapted = m.adapters->apply(rec, m.frame, m.cm, enc);
  else
    for (size_t i = 0; i < 4; ++i) adapted[i] = enc.levels[i].feats;
  lap(times_.adapters);
  if (options_.count_flops) set_conv_log(&conv_log, "backbone");
  Tensor voxel_out = m.backbone.decode(rec, m.frame, m.cm, enc, adapted);
  Tensor point_feats = sparse::slice_to_points(rec, m.frame, voxel_out, vox.point_voxel);
  lap(times_.backbone);
  times_.backbone += enc_ms;

  PoolingResult pool = geo_pool(rec, m.frame, weights_, point_feats, xyz, sp, in.num_superpoints);
  lap(times_.pooling);
  DecoderOptions dopt;
  dopt.last_level_logits = !options_.dump_dir.empty();  // post-processing needs only the top-k rows
  DecoderResult dec = query_decoder(rec, m.frame, weights_, cfg, pool, point_feats, xyz, dopt);
  lap(times_.decoder);
  FrameInstances out = postprocess(rec, weights_, cfg, dec, pool);
  lap(times_.postprocess);
  set_conv_log(nullptr, "");
  stats_.voxels[0] = vox.voxels.size();
  for (size_t i = 0; i < 4; ++i) stats_.voxels[i + 1] = enc.levels[i].size();
  stats_.kept_candidates = std::min<int64_t>(in.num_superpoints, cfg.topk_insts);
  stats_.instances = int64_t(out.size());
  for (const ConvLogEntry& e : conv_log) {
    uint64_t pairs = e.map->n_out;
    if (!e.map->identity) {
      std::vector<int32_t> nb(size_t(e.map->n_out) * e.map->volume);
      if (!nb.empty()) ctx_.download(e.map->neighbors, nb.data(), nb.size() * 4);
      pairs = uint64_t(std::count_if(nb.begin(), nb.end(), [](int32_t v) { return v >= 0; }));
    }
    stats_.convs.push_back({e.stage, pairs, e.cin, e.cout});
  }

  if (!options_.dump_dir.empty()) {
    StageDump d(ctx_, options_.dump_dir, in.frame_index);
    d.coords("voxel_coords", vox.voxels.coords);
    d.f32("point_feats", point_feats);
    d.f32("sp_feats", pool.sp_feats);
    d.f32("sp_xyz", pool.sp_xyz);
    d.f32("gap_weights", pool.weights);
    for (size_t l = 0; l < dec.mask_logits.size(); ++l)
      if (!dec.mask_logits[l].empty()) d.f32("mask_logits_" + std::to_string(l), dec.mask_logits[l]);
    d.f32("cls_logits", dec.cls);
    if (!dec.boxes.empty()) d.f32("boxes", dec.boxes);
    d.f32("sem_logits", dec.sem);
    d.f32("queries", dec.queries);
    d.f32("out_p1", enc.out_p1.feats);
    for (size_t i = 0; i < 4; ++i) {
      std::string l = "level" + std::to_string(i);
      d.coords(l + "_coords", enc.levels[i].coords);
      d.f32(l + "_raw", enc.levels[i].feats);
      d.f32(l + "_adapted", adapted[i]);
    }
    d.instances(out);
  }
  return out;
}

}  // namespace esam::model
