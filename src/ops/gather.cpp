// Row gather/scatter: argument checks and the 2-D grid of shaders/index_rows.comp.
#include "esam/ops/gather.h"

#include <algorithm>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/fast_div.h"
#include "ops/flat_grid.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {

struct IndexRowsPush {
  uint32_t total, C, c_magic, c_shift, rows;
};
constexpr uint32_t kWorkgroup = 64;
constexpr uint32_t kPerInvocation = 4;

// Elements per row (everything after dim 0); src and out must agree on the trailing dims.
uint64_t row_size(const Tensor& src, const Tensor& idx, const Tensor& out, const char* where) {
  require(src.dtype == DType::f32 && out.dtype == DType::f32, where,
          "src and out must be f32, got " + src.describe() + " and " + out.describe());
  require(idx.dtype == DType::i32, where, "idx must be i32, got " + idx.describe());
  require(!src.shape.empty() && src.shape.size() == out.shape.size() &&
              std::equal(src.shape.begin() + 1, src.shape.end(), out.shape.begin() + 1),
          where, "src " + src.describe() + " and out " + out.describe() + " must have the same dims after dim 0");
  uint64_t C = 1;
  for (size_t d = 1; d < src.shape.size(); ++d) C *= uint64_t(src.shape[d]);
  detail::require_u32_elements(uint64_t(src.numel()), where, "src " + src.describe());
  detail::require_u32_elements(uint64_t(out.numel()), where, "out " + out.describe());
  return C;
}

// n: rows of the side walked in index order ([n, C], one per idx entry); rows: row count of the other side.
void record(gpu::Recorder& rec, bool scatter, const Tensor& src, const Tensor& idx, const Tensor& out, uint64_t n,
            uint64_t C, uint64_t rows, const char* where) {
  const uint64_t total = n * C;
  if (total == 0) return;
  const bool vec4 = C % 4 == 0 && src.view.offset % 16 == 0;
  auto& p = rec.context().pipeline(
      "index_rows", {{"local_size_x", kWorkgroup}, {"SCATTER", scatter ? 1u : 0u}, {"VEC4", vec4 ? 1u : 0u}});
  const auto g = detail::flat_grid(detail::ceil_div(total, kWorkgroup * kPerInvocation), where);
  const auto div = detail::fast_div(uint32_t(C));
  const IndexRowsPush push{uint32_t(total), uint32_t(C), div.magic, div.shift, uint32_t(rows)};
  rec.dispatch(p, {gpu::in(src, vec4 ? 4 : 1), gpu::in(idx), gpu::out(out)}, push, g.x, g.y, 1, where);
}

}  // namespace

void gather_rows(gpu::Recorder& rec, const Tensor& src, const Tensor& idx, const Tensor& out) {
  const char* where = "gather_rows";
  const uint64_t C = row_size(src, idx, out, where);
  require(idx.numel() == out.shape[0], where,
          "idx " + idx.describe() + " must have one entry per row of out " + out.describe());
  record(rec, false, src, idx, out, uint64_t(out.shape[0]), C, uint64_t(src.shape[0]), where);
}

void scatter_rows(gpu::Recorder& rec, const Tensor& src, const Tensor& idx, const Tensor& out) {
  const char* where = "scatter_rows";
  const uint64_t C = row_size(src, idx, out, where);
  require(idx.numel() == src.shape[0], where,
          "idx " + idx.describe() + " must have one entry per row of src " + src.describe());
  record(rec, true, src, idx, out, uint64_t(src.shape[0]), C, uint64_t(out.shape[0]), where);
}

}  // namespace esam::ops
