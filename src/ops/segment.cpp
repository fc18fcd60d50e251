// Segment reduction: ids -> clamped sort keys (segment_keys), stable argsort of the keys, then one
// invocation per (segment, 4 columns) reduces the segment's rows in order (segment_reduce).
#include "esam/ops/segment.h"

#include <bit>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/ops/sort.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {
struct KeysPush {
  uint32_t n, segments;
};
struct ReducePush {
  uint32_t n, segments, cols, col4s;
};
constexpr uint32_t kWorkgroup = 64;
}  // namespace

void segment_reduce(gpu::Recorder& rec, const Tensor& values, const Tensor& segment_ids, const Tensor& out,
                    SegmentOp op) {
  const char* where = "segment_reduce";
  require(values.dtype == DType::f32 && out.dtype == DType::f32, where,
          "values and out must be f32, got " + values.describe() + " -> " + out.describe());
  require(detail::is_32bit_int(segment_ids.dtype), where,
          "segment_ids must be i32 or u32, got " + segment_ids.describe());
  require(values.shape.size() == 1 || values.shape.size() == 2, where,
          "values must be [N] or [N, C], got " + values.describe());
  require(out.shape.size() == values.shape.size(), where,
          "out must be " + std::string(values.shape.size() == 1 ? "[S]" : "[S, C]") + " like values, got " +
              out.describe());
  require(op == SegmentOp::sum || op == SegmentOp::mean || op == SegmentOp::max, where, "unknown SegmentOp");
  const int64_t n = values.dim(0), cols = values.shape.size() == 2 ? values.dim(1) : 1, segments = out.dim(0);
  require(out.cols() == cols || values.shape.size() == 1, where,
          "out " + out.describe() + " and values " + values.describe() + " differ in the number of columns");
  require(segment_ids.numel() == n, where,
          "segment_ids " + segment_ids.describe() + " must have one id per row of " + values.describe());
  require(uint64_t(n) * uint64_t(cols) < (1ull << 32) && uint64_t(segments) * uint64_t(cols) < (1ull << 32), where,
          "N·C and S·C must stay below 2^32");
  require(!detail::overlaps(out, values) && !detail::overlaps(out, segment_ids), where,
          "out must not overlap the inputs");
  if (out.empty()) return;
  if (n == 0) {  // every segment is empty
    rec.fill(out, 0);
    return;
  }

  auto& ctx = rec.context();
  const uint32_t N = uint32_t(n), S = uint32_t(segments), C = uint32_t(cols);
  // Keys in [0, S] (S marks an out-of-range id), so bit_width(S) bits sort them completely.
  const Tensor keys = rec.scratch(DType::u32, {n});
  const uint32_t key_groups = uint32_t((uint64_t(N) + 4 * kWorkgroup - 1) / (4 * kWorkgroup));
  const detail::Grid kg = detail::flat_grid(key_groups, where);
  rec.dispatch(ctx.pipeline("segment_keys", {{"local_size_x", kWorkgroup}}), {gpu::in(segment_ids, 4), gpu::out(keys)},
               KeysPush{N, S}, kg.x, kg.y, 1, "segment_keys");
  const Tensor sorted_keys = rec.scratch(DType::u32, {n});
  const Tensor sorted_rows = rec.scratch(DType::u32, {n});
  argsort_u32(rec, keys, sorted_keys, sorted_rows, uint32_t(std::bit_width(S)));

  const uint32_t col4s = (C + 3) / 4;
  const bool vec4 = C % 4 == 0;
  const detail::Grid rg = detail::flat_grid((uint64_t(S) * col4s + kWorkgroup - 1) / kWorkgroup, where);
  auto& p =
      ctx.pipeline("segment_reduce", {{"local_size_x", kWorkgroup}, {"OP", uint32_t(op)}, {"VEC4", vec4 ? 1u : 0u}});
  rec.dispatch(p, {gpu::in(sorted_keys), gpu::in(sorted_rows), gpu::in(values, vec4 ? 4 : 1), gpu::out(out)},
               ReducePush{N, S, C, col4s}, rg.x, rg.y, 1, "segment_reduce");
}

}  // namespace esam::ops
