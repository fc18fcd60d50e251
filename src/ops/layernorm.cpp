// LayerNorm: argument checks and the lane layout of shaders/layernorm.comp.
#include "esam/ops/layernorm.h"

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/row_layout.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {
struct LayerNormPush {
  uint32_t rows, C;
  float eps;
};
}  // namespace

void layer_norm(gpu::Recorder& rec, const Tensor& x, const Tensor* gamma, const Tensor* beta, const Tensor& out,
                float eps) {
  const char* where = "layer_norm";
  require(x.dtype == DType::f32 && !x.shape.empty(), where, "x must be an f32 tensor [..., C], got " + x.describe());
  require(out.dtype == DType::f32 && out.shape == x.shape, where,
          "out must be f32 with the shape of x " + x.describe() + ", got " + out.describe());
  const int64_t C = x.cols();
  for (const Tensor* t : {gamma, beta}) {
    if (!t) continue;
    require(t->dtype == DType::f32 && t->numel() == C, where,
            std::string(t == gamma ? "gamma " : "beta ") + t->describe() +
                " must be f32 with C = " + std::to_string(C) + " elements for x " + x.describe());
  }
  require(eps >= 0.f, where, "eps must be >= 0, got " + std::to_string(eps));
  const uint64_t rows = uint64_t(x.rows());
  if (rows * uint64_t(C) == 0) return;
  detail::require_u32_elements(rows * uint64_t(C), where, "x " + x.describe());
  bool vec4 = C % 4 == 0 && x.view.offset % 16 == 0;
  for (const Tensor* t : {gamma, beta}) vec4 = vec4 && (!t || t->view.offset % 16 == 0);
  const auto l = detail::row_layout(rec.context().caps(), rows, vec4 ? uint64_t(C) / 4 : uint64_t(C), where);
  auto& p = rec.context().pipeline("layernorm", {{"local_size_x", detail::kRowWorkgroup},
                                                 {"LANES", l.lanes},
                                                 {"VEC4", vec4 ? 1u : 0u},
                                                 {"HAS_GAMMA", gamma ? 1u : 0u},
                                                 {"HAS_BETA", beta ? 1u : 0u}});
  const uint32_t comps = vec4 ? 4 : 1;
  const LayerNormPush push{uint32_t(rows), uint32_t(C), eps};
  rec.dispatch(p,
               {gpu::in(x, comps), gpu::in(gamma ? *gamma : x, comps), gpu::in(beta ? *beta : x, comps), gpu::out(out)},
               push, l.grid.x, l.grid.y, 1, "layer_norm");
}

}  // namespace esam::ops
