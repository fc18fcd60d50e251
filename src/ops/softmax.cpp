// Row softmax: argument checks and the lane layout of shaders/softmax.comp.
#include "esam/ops/softmax.h"

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/row_layout.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {
struct SoftmaxPush {
  uint32_t rows, C;
};
}  // namespace

void softmax_rows(gpu::Recorder& rec, const Tensor& x, const Tensor* mask, const Tensor& out) {
  const char* where = "softmax_rows";
  require(x.dtype == DType::f32 && !x.shape.empty(), where, "x must be an f32 tensor [..., C], got " + x.describe());
  require(out.dtype == DType::f32 && out.shape == x.shape, where,
          "out must be f32 with the shape of x " + x.describe() + ", got " + out.describe());
  require(!mask || (mask->dtype == DType::u8 && mask->shape == x.shape), where,
          "mask must be u8 with the shape of x " + x.describe() + ", got " + (mask ? mask->describe() : ""));
  const uint64_t rows = uint64_t(x.rows()), C = uint64_t(x.cols());
  if (rows * C == 0) return;
  detail::require_u32_elements(rows * C, where, "x " + x.describe());
  const bool vec4 = C % 4 == 0 && x.view.offset % 16 == 0 && (!mask || mask->view.offset % 16 == 0);
  const auto l = detail::row_layout(rec.context().caps(), rows, vec4 ? C / 4 : C, where);
  auto& p = rec.context().pipeline("softmax", {{"local_size_x", detail::kRowWorkgroup},
                                               {"LANES", l.lanes},
                                               {"VEC4", vec4 ? 1u : 0u},
                                               {"HAS_MASK", mask ? 1u : 0u}});
  const uint32_t comps = vec4 ? 4 : 1;
  const SoftmaxPush push{uint32_t(rows), uint32_t(C)};
  rec.dispatch(p, {gpu::in(x, comps), gpu::in(mask ? *mask : x, comps), gpu::out(out)}, push, l.grid.x, l.grid.y, 1,
               "softmax_rows");
}

}  // namespace esam::ops
