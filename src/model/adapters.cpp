// Memory adapters (docs/inference.md §3.4). Per level with C channels, given a context tensor X ⊇ current voxels:
//   h = BN(convert([d1(X), d3(X), mean(X)])),  out[c] = ReLU(F_cur[c] + h[c]) at the current voxels.
#include "esam/model/adapters.h"

#include <cmath>
#include <limits>

#include "esam/error.h"
#include "esam/ops/elementwise.h"
#include "esam/ops/gather.h"
#include "esam/sparse/sparse_ops.h"

namespace esam::model {

using gpu::DType;
using gpu::Tensor;

MemoryAdapters::MemoryAdapters(gpu::Context& ctx, const Weights& w) : ctx_(ctx), scale_(w.config().memory_scale) {
  for (int i = 0; i < 4; ++i) {
    std::string n = std::to_string(i);
    Level& l = levels_[size_t(i)];
    l.d1 = FoldedConv::load(ctx, w, "memory.conv_d1." + n + ".0", "memory.conv_d1." + n + ".1.bn", 3);
    l.d3 = FoldedConv::load(ctx, w, "memory.conv_d3." + n + ".0", "memory.conv_d3." + n + ".1.bn", 3);
    l.convert = FoldedConv::load(ctx, w, "memory.conv_convert." + n + ".0", "memory.conv_convert." + n + ".1.bn", 1);
    l.channels = l.d1.cout;
    require(l.convert.cin == 3 * l.channels, "model weights", "memory.conv_convert." + n + " must be [3C, C]");
  }
  for (auto& a : arenas_) a = std::make_unique<gpu::Arena>(ctx, "adapter memory", gpu::MemoryKind::device, 16ull << 20);
}

MemoryAdapters::~MemoryAdapters() = default;

void MemoryAdapters::reset() {
  has_memory_ = false;
  memory_ = {};
  for (auto& a : arenas_) a->reset();
}

std::array<uint32_t, 4> MemoryAdapters::memory_sizes() const {
  std::array<uint32_t, 4> s{};
  if (has_memory_)
    for (size_t i = 0; i < 4; ++i) s[i] = memory_[i].size();
  return s;
}

Tensor MemoryAdapters::adapt(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm, const Level& l,
                             const sparse::SparseTensor& X, const sparse::SparseTensor& cur) const {
  const int64_t nx = X.size();
  Tensor a = l.d1.apply(rec, arena, X.feats, cm.submanifold(rec, X.coords, X.stride, 3, 1), true);
  Tensor b = l.d3.apply(rec, arena, X.feats, cm.submanifold(rec, X.coords, X.stride, 3, 3), true);
  // The global mean of X, broadcast to every voxel of X by gathering row 0.
  Tensor g = sparse::mean_features(rec, arena, X);
  Tensor zeros = arena.tensor(DType::i32, {nx});
  rec.fill(zeros, 0);
  Tensor gb = arena.tensor(DType::f32, {nx, int64_t(l.channels)});
  ops::gather_rows(rec, g, zeros, gb);
  Tensor abg = sparse::concat_channels(rec, arena, sparse::concat_channels(rec, arena, a, b), gb);
  Tensor h = l.convert.apply(rec, arena, abg, cm.submanifold(rec, X.coords, X.stride, 1), false);
  // X ⊇ current voxels, so h is defined at every current coordinate.
  Tensor hc = &X == &cur ? h : sparse::features_at(rec, arena, sparse::SparseTensor{X.coords, h, X.stride}, cur.coords);
  Tensor out = arena.tensor(DType::f32, cur.feats.shape);
  ops::binary(rec, ops::Binary::add, cur.feats, hc, out);
  ops::unary(rec, ops::Unary::relu, out, out);
  return out;
}

std::array<Tensor, 4> MemoryAdapters::apply(gpu::Recorder& rec, gpu::Arena& arena, sparse::CoordinateManager& cm,
                                            const EncoderOutput& enc) {
  std::array<Tensor, 4> adapted;
  gpu::Arena& next = *arenas_[1 - current_arena_];
  next.reset();  // held the memory of two frames ago; that frame's GPU work has completed
  for (size_t i = 0; i < 4; ++i) {
    const sparse::SparseTensor& cur = enc.levels[i];
    const Level& l = levels_[i];
    require(cur.channels() == l.channels, "MemoryAdapters", "level " + std::to_string(i) + " has the wrong width");
    if (!has_memory_) {
      adapted[i] = adapt(rec, arena, cm, l, cur, cur);
      // Official quirk: the first frame's memory is the adapted (post-ReLU) features.
      sparse::SparseTensor m{next.tensor(DType::i32, cur.coords.shape), next.tensor(DType::f32, cur.feats.shape),
                             cur.stride};
      rec.copy(cur.coords, m.coords);
      rec.copy(adapted[i], m.feats);
      memory_[i] = m;
      continue;
    }
    // Memory update with the raw current features, then the 2.5× neighbourhood of the current frame.
    sparse::SparseTensor updated = sparse::union_max(rec, next, cur, memory_[i]);  // submits and waits
    std::vector<int32_t> coords(size_t(cur.size()) * 4);
    ctx_.download(cur.coords, coords.data(), coords.size() * 4);
    std::array<int32_t, 3> lo{}, hi{};
    for (int d = 0; d < 3; ++d) {
      int32_t mn = std::numeric_limits<int32_t>::max(), mx = std::numeric_limits<int32_t>::min();
      for (size_t v = 0; v < cur.size(); ++v) {
        mn = std::min(mn, coords[4 * v + size_t(d)]);
        mx = std::max(mx, coords[4 * v + size_t(d)]);
      }
      // min − margin ≤ c ≤ max + margin with margin = (scale − 1)/2 · (max − min), for integer c.
      double margin = double((scale_ - 1.f) / 2.f) * double(mx - mn);
      lo[size_t(d)] = int32_t(std::ceil(double(mn) - margin));
      hi[size_t(d)] = int32_t(std::floor(double(mx) + margin));
    }
    sparse::SparseTensor X = sparse::select_box(rec, arena, updated, lo, hi);
    adapted[i] = adapt(rec, arena, cm, l, X, cur);
    memory_[i] = updated;
  }
  has_memory_ = true;
  current_arena_ = 1 - current_arena_;
  return adapted;
}

}  // namespace esam::model
