// Window partition / reverse: shape checks and one flat dispatch of shaders/window_shuffle.comp each.
#include "esam/ops/window.h"

#include <string>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/fast_div.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Shape;
using gpu::Tensor;

namespace {

constexpr uint32_t kWorkgroup = 64;

struct WindowPush {
  uint32_t total, units, H, W, win, nh, nw;
  uint32_t u_magic, u_shift;
  uint32_t a_magic, a_shift, a;
  uint32_t b_magic, b_shift, b;
  uint32_t c_magic, c_shift, c;
  uint32_t win_magic, win_shift;
};

struct Geometry {
  uint32_t B, H, W, C, nh, nw;
};

Geometry geometry(const Tensor& map, uint32_t win, const char* where, const char* name) {
  require(map.dtype == DType::f32 && map.shape.size() == 4, where,
          std::string(name) + " must be f32 [B, H, W, C], got " + map.describe());
  require(win >= 1, where, "win must be >= 1");
  Geometry g{uint32_t(map.shape[0]), uint32_t(map.shape[1]), uint32_t(map.shape[2]), uint32_t(map.shape[3]), 0, 0};
  g.nh = (g.H + win - 1) / win;
  g.nw = (g.W + win - 1) / win;
  return g;
}

Shape windows_shape(const Geometry& g, uint32_t win) { return {int64_t(g.B) * g.nh * g.nw, int64_t(win) * win, g.C}; }

void record(gpu::Recorder& rec, bool reverse, const Tensor& src, const Tensor* residual, const Tensor& out,
            const Geometry& g, uint32_t win, const char* where) {
  detail::require_u32_elements(uint64_t(src.numel()), where, "input " + src.describe());
  detail::require_u32_elements(uint64_t(out.numel()), where, "out " + out.describe());
  if (out.numel() == 0) return;
  bool vec4 = g.C % 4 == 0 && src.view.offset % 16 == 0 && out.view.offset % 16 == 0;
  if (residual) vec4 = vec4 && residual->view.offset % 16 == 0;
  const uint32_t units = vec4 ? g.C / 4 : g.C;
  const uint64_t total = uint64_t(out.numel()) / (vec4 ? 4 : 1);
  const uint32_t a = reverse ? g.W : win * win, b = reverse ? g.H : g.nw, c = reverse ? 1 : g.nh;
  const auto ud = detail::fast_div(units), ad = detail::fast_div(a), bd = detail::fast_div(b), cd = detail::fast_div(c),
             wd = detail::fast_div(win);
  const WindowPush push{uint32_t(total), units,    g.H,      g.W,     win,      g.nh,     g.nw, ud.magic,
                        ud.shift,        ad.magic, ad.shift, a,       bd.magic, bd.shift, b,    cd.magic,
                        cd.shift,        c,        wd.magic, wd.shift};
  auto& p = rec.context().pipeline("window_shuffle", {{"local_size_x", kWorkgroup},
                                                      {"REVERSE", reverse ? 1u : 0u},
                                                      {"VEC4", vec4 ? 1u : 0u},
                                                      {"HAS_RESIDUAL", residual ? 1u : 0u}});
  const uint32_t comps = vec4 ? 4 : 1;
  const auto grid = detail::flat_grid(detail::ceil_div(total, kWorkgroup), where);
  rec.dispatch(p, {gpu::in(src, comps), gpu::in(residual ? *residual : src, comps), gpu::out(out)}, push, grid.x,
               grid.y, 1, where);
}

}  // namespace

void window_partition(gpu::Recorder& rec, const Tensor& x, uint32_t win, const Tensor& out) {
  const char* where = "window_partition";
  const Geometry g = geometry(x, win, where, "x");
  const Shape want = windows_shape(g, win);
  require(out.dtype == DType::f32 && out.shape == want, where,
          "out must be f32" + gpu::shape_str(want) + " for x " + x.describe() + " and win " + std::to_string(win) +
              ", got " + out.describe());
  require(!detail::overlaps(out, x), where, "out must not overlap x");
  record(rec, false, x, nullptr, out, g, win, where);
}

void window_reverse(gpu::Recorder& rec, const Tensor& windows, uint32_t win, const Tensor* residual,
                    const Tensor& out) {
  const char* where = "window_reverse";
  const Geometry g = geometry(out, win, where, "out");
  const Shape want = windows_shape(g, win);
  require(windows.dtype == DType::f32 && windows.shape == want, where,
          "windows must be f32" + gpu::shape_str(want) + " for out " + out.describe() + " and win " +
              std::to_string(win) + ", got " + windows.describe());
  require(!detail::overlaps(out, windows), where, "out must not overlap windows");
  if (residual) {
    require(residual->dtype == DType::f32 && residual->shape == out.shape, where,
            "residual must be f32 with the shape of out " + out.describe() + ", got " + residual->describe());
    // The same tensor is fine (each element is read before it is written); a partial overlap is not.
    const bool same = residual->view.buffer() == out.view.buffer() && residual->view.offset == out.view.offset;
    require(same || !detail::overlaps(*residual, out), where, "residual must be out itself or not overlap it");
  }
  record(rec, true, windows, residual, out, g, win, where);
}

}  // namespace esam::ops
