// Row reductions: argument checks and the lane layout of shaders/row_reduce.comp.
#include "esam/ops/row_reduce.h"

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/row_layout.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {
struct ReducePush {
  uint32_t rows, C;
};
}  // namespace

void reduce_rows(gpu::Recorder& rec, RowReduce op, const Tensor& x, const Tensor& out) {
  const char* where = "reduce_rows";
  require(x.dtype == DType::f32 && !x.shape.empty(), where, "x must be an f32 tensor [..., C], got " + x.describe());
  const uint64_t rows = uint64_t(x.rows()), C = uint64_t(x.cols());
  const DType want = op == RowReduce::argmax ? DType::u32 : DType::f32;
  require(out.dtype == want && uint64_t(out.numel()) == rows, where,
          "out must be " + std::string(gpu::dtype_name(want)) + " with " + std::to_string(rows) +
              " elements (rows of x " + x.describe() + "), got " + out.describe());
  if (rows == 0) return;
  require(C > 0 || op == RowReduce::sum, where, "max/argmax of empty rows is undefined: x is " + x.describe());
  detail::require_u32_elements(rows * C, where, "x " + x.describe());
  const bool vec4 = C % 4 == 0 && x.view.offset % 16 == 0;
  // max and argmax do not depend on how a row is split over lanes, so their lanes follow the row length only:
  // a frame with more or fewer rows (queries) than any before does not build a new pipeline mid-stream.
  auto l = detail::row_layout(rec.context().caps(), op == RowReduce::sum ? rows : 1, vec4 ? C / 4 : C, where);
  l.grid = detail::flat_grid(detail::ceil_div(rows, detail::kRowWorkgroup / l.lanes), where);
  auto& p = rec.context().pipeline(
      "row_reduce",
      {{"local_size_x", detail::kRowWorkgroup}, {"LANES", l.lanes}, {"OP", uint32_t(op)}, {"VEC4", vec4 ? 1u : 0u}});
  const ReducePush push{uint32_t(rows), uint32_t(C)};
  rec.dispatch(p, {gpu::in(x, vec4 ? 4 : 1), gpu::out(out)}, push, l.grid.x, l.grid.y, 1, "reduce_rows");
}

}  // namespace esam::ops
