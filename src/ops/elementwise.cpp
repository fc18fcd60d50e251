// Elementwise ops: argument checks, the RGBA32F/R32F choice and the 2-D grid of shaders/elementwise.comp.
#include "esam/ops/elementwise.h"

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/fast_div.h"
#include "ops/flat_grid.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {

// Op codes of shaders/elementwise.comp.
enum class EwOp : uint32_t { add = 0, mul = 1, affine = 2, relu = 3, gelu = 4, sigmoid = 5, exp = 6 };

struct EwPush {
  uint32_t n, C, c_magic, c_shift;
};
constexpr uint32_t kWorkgroup = 64;
constexpr uint32_t kPerInvocation = 4;

void require_f32(const Tensor& t, const char* where, const char* name) {
  require(t.dtype == DType::f32, where, std::string(name) + " must be f32, got " + t.describe());
}

void require_same_shape(const Tensor& a, const Tensor& b, const char* where) {
  require(a.shape == b.shape, where, "shape mismatch: " + a.describe() + " vs " + b.describe());
}

bool aligned16(const Tensor& t) { return t.view.offset % 16 == 0; }

void record(gpu::Recorder& rec, EwOp op, const Tensor& a, const Tensor& b, const Tensor& shift, const Tensor& out,
            uint32_t C, bool vec4, bool has_scale, bool has_shift, const char* label) {
  const uint64_t n = uint64_t(out.numel());
  if (n == 0) return;
  detail::require_u32_elements(n, label, out.describe());
  auto& p = rec.context().pipeline("elementwise", {{"local_size_x", kWorkgroup},
                                                   {"OP", uint32_t(op)},
                                                   {"VEC4", vec4 ? 1u : 0u},
                                                   {"HAS_SCALE", has_scale ? 1u : 0u},
                                                   {"HAS_SHIFT", has_shift ? 1u : 0u}});
  const uint32_t comps = vec4 ? 4 : 1;
  const auto g = detail::flat_grid(detail::ceil_div(n, kWorkgroup * kPerInvocation), label);
  const auto div = detail::fast_div(C);
  const EwPush push{uint32_t(n), C, div.magic, div.shift};
  rec.dispatch(p, {gpu::in(a, comps), gpu::in(b, comps), gpu::in(shift, comps), gpu::out(out)}, push, g.x, g.y, 1,
               label);
}

}  // namespace

void unary(gpu::Recorder& rec, Unary op, const Tensor& x, const Tensor& out) {
  const char* where = "unary";
  require_f32(x, where, "x");
  require_f32(out, where, "out");
  require_same_shape(x, out, where);
  const EwOp code = op == Unary::relu      ? EwOp::relu
                    : op == Unary::gelu    ? EwOp::gelu
                    : op == Unary::sigmoid ? EwOp::sigmoid
                                           : EwOp::exp;
  const bool vec4 = x.numel() % 4 == 0 && aligned16(x);
  record(rec, code, x, x, x, out, 1, vec4, false, false, where);
}

void binary(gpu::Recorder& rec, Binary op, const Tensor& a, const Tensor& b, const Tensor& out) {
  const char* where = "binary";
  require_f32(a, where, "a");
  require_f32(b, where, "b");
  require_f32(out, where, "out");
  require_same_shape(a, b, where);
  require_same_shape(a, out, where);
  const bool vec4 = a.numel() % 4 == 0 && aligned16(a) && aligned16(b);
  record(rec, op == Binary::add ? EwOp::add : EwOp::mul, a, b, a, out, 1, vec4, false, false, where);
}

void channel_affine(gpu::Recorder& rec, const Tensor& x, const Tensor* scale, const Tensor* shift, const Tensor& out) {
  const char* where = "channel_affine";
  require_f32(x, where, "x");
  require_f32(out, where, "out");
  require_same_shape(x, out, where);
  require(!x.shape.empty(), where, "x must have at least one dimension, got " + x.describe());
  const int64_t C = x.cols();
  for (const Tensor* t : {scale, shift}) {
    if (!t) continue;
    require_f32(*t, where, t == scale ? "scale" : "shift");
    require(t->numel() == C, where,
            std::string(t == scale ? "scale " : "shift ") + t->describe() + " must have C = " + std::to_string(C) +
                " elements for x " + x.describe());
  }
  bool vec4 = C % 4 == 0 && aligned16(x);
  for (const Tensor* t : {scale, shift}) vec4 = vec4 && (!t || aligned16(*t));
  record(rec, EwOp::affine, x, scale ? *scale : x, shift ? *shift : x, out, uint32_t(C), vec4, scale != nullptr,
         shift != nullptr, where);
}

}  // namespace esam::ops
