// Sparse tensor ops of the memory adapters, built from the coordinate hash (lookups and miss flags),
// ops::compact, ops::gather_rows and ops::segment_reduce, plus small element-wise kernels
// (sparse_concat, sparse_union, sparse_box_flags, sparse_gather_coords).
#include "esam/sparse/sparse_ops.h"

#include "esam/error.h"
#include "esam/ops/gather.h"
#include "esam/ops/scan.h"
#include "esam/ops/segment.h"
#include "esam/sparse/sparse_hash.h"
#include "ops/fast_div.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

using gpu::DType;
using gpu::Tensor;

namespace {

struct ConcatPush {
  uint32_t total, C, c_magic, c_shift, Ca, Cb;
};
struct UnionPush {
  uint32_t total, C, c_magic, c_shift, nA;
};
struct BoxPush {
  uint32_t n;
  int32_t lo[3], hi[3];
};
struct CountPush {
  uint32_t n;
};

// Checks a sparse tensor (coords i32 [V, 4], feats f32 [V, C]) and returns V.
uint32_t check_tensor(const SparseTensor& t, const char* where, const char* what) {
  const uint32_t n = detail::coord_rows(t.coords, where, what);
  require(t.feats.dtype == DType::f32 && t.feats.shape.size() == 2 && t.feats.shape[0] == int64_t(n), where,
          std::string(what) + " features must be f32 [" + std::to_string(n) + ", C], got " + t.feats.describe());
  return n;
}

// gather_rows takes i32 indices; compacted u32 indices (< 2^31) are reinterpreted.
Tensor as_i32(Tensor t) {
  t.dtype = DType::i32;
  return t;
}

SparseTensor union_op(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& a, const SparseTensor& b, bool add,
                      const char* where) {
  const uint32_t na = check_tensor(a, where, "a"), nb = check_tensor(b, where, "b");
  const uint32_t C = a.channels();
  require(b.channels() == C, where, "a and b differ in channels: " + a.feats.describe() + " vs " + b.feats.describe());
  require(a.stride == b.stride, where, "a and b differ in tensor stride");
  require(C > 0, where, "the tensors have no channels");
  const int64_t n = int64_t(na) + nb;
  SparseTensor out;
  out.stride = a.stride;
  Tensor coords = arena.tensor(DType::i32, {n, 4});
  Tensor feats = arena.tensor(DType::f32, {n, int64_t(C)});
  if (nb == 0 || na == 0) {  // one side only: a copy in the documented order
    const SparseTensor& s = na ? a : b;
    if (s.size()) {
      rec.copy(s.coords, coords);
      rec.copy(s.feats, feats);
    }
    rec.run();  // as the general path: the result is ready on return
    out.coords = coords;
    out.feats = feats;
    return out;
  }
  const CoordHash hb = hash_build(rec, b.coords);
  const Tensor in_b = rec.scratch(DType::i32, {int64_t(na)});
  hash_lookup(rec, hb, a.coords, in_b);
  const CoordHash ha = hash_build(rec, a.coords);
  const Tensor in_a = rec.scratch(DType::i32, {int64_t(nb)});
  const Tensor miss = rec.scratch(DType::u32, {int64_t(nb)});
  detail::lookup_rows(rec, ha, b.coords, in_a, &miss, where, /*miss_flags=*/true);
  const Tensor new_b = rec.scratch(DType::u32, {int64_t(nb)});
  const Tensor count = rec.scratch(DType::u32, {1});
  ops::compact(rec, miss, new_b, count);
  const uint64_t total = uint64_t(n) * C;
  const auto div = ops::detail::fast_div(C);
  detail::dispatch_1d(rec, "sparse_union",
                      {gpu::in(a.coords, 4), gpu::in(b.coords, 4), gpu::in(a.feats), gpu::in(b.feats), gpu::in(in_b),
                       gpu::in(new_b), gpu::in(count), gpu::out(coords), gpu::out(feats)},
                      UnionPush{uint32_t(total), C, div.magic, div.shift, na}, total, where, {{"ADD", add ? 1u : 0u}});
  rec.run();
  const uint32_t extra = detail::download_u32(rec.context(), count);
  out.coords = detail::first_rows(coords, na + extra);
  out.feats = detail::first_rows(feats, na + extra);
  return out;
}

}  // namespace

Tensor concat_channels(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& a, const Tensor& b) {
  const char* where = "concat_channels";
  require(a.dtype == DType::f32 && b.dtype == DType::f32 && a.shape.size() == 2 && b.shape.size() == 2 &&
              a.shape[0] == b.shape[0],
          where, "expects f32 [V, Ca] and [V, Cb] with the same V, got " + a.describe() + " and " + b.describe());
  const uint32_t V = uint32_t(a.shape[0]), Ca = uint32_t(a.shape[1]), Cb = uint32_t(b.shape[1]), C = Ca + Cb;
  Tensor out = arena.tensor(DType::f32, {int64_t(V), int64_t(C)});
  if (out.empty()) return out;
  if (Ca == 0 || Cb == 0) {
    rec.copy(Ca ? a : b, out);
    return out;
  }
  // Whole texels per row (the network's channel counts): vec4 copies.
  const uint32_t unit =
      Ca % 4 == 0 && Cb % 4 == 0 && a.view.offset % 16 == 0 && b.view.offset % 16 == 0 && out.view.offset % 16 == 0 ? 4
                                                                                                                    : 1;
  const uint64_t total = uint64_t(V) * C / unit;
  const auto div = ops::detail::fast_div(C / unit);
  detail::dispatch_1d(rec, unit == 4 ? "sparse_concat4" : "sparse_concat",
                      {gpu::in(a, unit), gpu::in(b, unit), gpu::out(out)},
                      ConcatPush{uint32_t(total), C / unit, div.magic, div.shift, Ca / unit, Cb / unit}, total, where);
  return out;
}

SparseTensor union_max(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& a, const SparseTensor& b) {
  return union_op(rec, arena, a, b, false, "union_max");
}

SparseTensor union_add(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& a, const SparseTensor& b) {
  return union_op(rec, arena, a, b, true, "union_add");
}

SparseTensor select_box(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t, const std::array<int32_t, 3>& lo,
                        const std::array<int32_t, 3>& hi) {
  const char* where = "select_box";
  const uint32_t n = check_tensor(t, where, "t");
  const int64_t C = t.feats.shape[1];
  SparseTensor out;
  out.stride = t.stride;
  Tensor coords = arena.tensor(DType::i32, {int64_t(n), 4});
  Tensor feats = arena.tensor(DType::f32, {int64_t(n), C});
  if (n == 0) {
    out.coords = coords;
    out.feats = feats;
    return out;
  }
  const Tensor flags = rec.scratch(DType::u32, {int64_t(n)});
  detail::dispatch_1d(rec, "sparse_box_flags", {gpu::in(t.coords, 4), gpu::out(flags)},
                      BoxPush{n, {lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}}, n, where);
  const Tensor idx = rec.scratch(DType::u32, {int64_t(n)});
  const Tensor count = rec.scratch(DType::u32, {1});
  rec.fill(idx, 0xFFFFFFFFu);  // rows past the count gather zeros (-1) and are cut below
  ops::compact(rec, flags, idx, count);
  detail::dispatch_1d(rec, "sparse_gather_coords",
                      {gpu::in(t.coords, 4), gpu::in(idx), gpu::in(count), gpu::out(coords)}, CountPush{n}, n, where);
  if (C > 0) ops::gather_rows(rec, t.feats, as_i32(idx), feats);
  rec.run();
  const uint32_t m = detail::download_u32(rec.context(), count);
  out.coords = detail::first_rows(coords, m);
  out.feats = detail::first_rows(feats, m);
  return out;
}

Tensor mean_features(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t) {
  const char* where = "mean_features";
  const uint32_t n = check_tensor(t, where, "t");
  Tensor out = arena.tensor(DType::f32, {1, t.feats.shape[1]});
  if (out.empty()) return out;
  if (n == 0) {
    rec.fill(out, 0);
    return out;
  }
  const Tensor ids = rec.scratch(DType::u32, {int64_t(n)});
  rec.fill(ids, 0);  // one segment: the deterministic segment mean over all rows
  ops::segment_reduce(rec, t.feats, ids, out, ops::SegmentOp::mean);
  return out;
}

Tensor features_at(gpu::Recorder& rec, gpu::Arena& arena, const SparseTensor& t, const Tensor& queries) {
  const char* where = "features_at";
  check_tensor(t, where, "t");
  const uint32_t m = detail::coord_rows(queries, where, "queries");
  Tensor out = arena.tensor(DType::f32, {int64_t(m), t.feats.shape[1]});
  if (out.empty()) return out;
  const Tensor idx = rec.scratch(DType::i32, {int64_t(m)});
  if (t.size() == 0) {
    rec.fill(out, 0);
    return out;
  }
  hash_lookup(rec, hash_build(rec, t.coords), queries, idx);
  ops::gather_rows(rec, t.feats, idx, out);
  return out;
}

Tensor slice_to_points(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& voxel_feats, const Tensor& point_voxel) {
  require(voxel_feats.shape.size() == 2, "slice_to_points",
          "voxel_feats must be f32 [V, C], got " + voxel_feats.describe());
  Tensor out = arena.tensor(DType::f32, {point_voxel.numel(), voxel_feats.shape[1]});
  ops::gather_rows(rec, voxel_feats, point_voxel, out);
  return out;
}

}  // namespace esam::sparse
