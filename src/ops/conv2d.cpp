// Dense, depthwise and 2×2 transposed convolutions over channels-last maps: argument checks, then
// im2col + GEMM (dense), a direct kernel (depthwise), or a weight repack + two strided GEMMs (transposed).
#include "esam/ops/conv2d.h"

#include <algorithm>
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
// im2col is done in row chunks of at most this many bytes, reusing one scratch block (the recorder puts a
// barrier between a chunk's GEMM and the next chunk's im2col).
constexpr uint64_t kIm2colChunkBytes = 32ull << 20;
// Rows per GEMM call (im2col chunks and 1×1 convs are split at this size).
constexpr uint64_t kGemmMaxRows = 1ull << 20;
constexpr uint32_t kDepthwisePixels = 8;  // output columns per depthwise invocation
constexpr uint32_t kMaxKernel = 7;        // depthwise kernel sizes (the kernel loops are unrolled)

void require_f32(const Tensor& t, const char* where, const char* name) {
  require(t.dtype == DType::f32, where, std::string(name) + " must be f32, got " + t.describe());
  detail::require_u32_elements(uint64_t(t.numel()), where, std::string(name) + " " + t.describe());
}

struct Map {
  uint32_t B, H, W, C;
};

Map map_of(const Tensor& t, const char* where, const char* name) {
  require(t.shape.size() == 4, where, std::string(name) + " must be [B, H, W, C], got " + t.describe());
  return {uint32_t(t.shape[0]), uint32_t(t.shape[1]), uint32_t(t.shape[2]), uint32_t(t.shape[3])};
}

// Output size of a padded strided window; 0 when the kernel does not fit.
uint32_t out_size(uint32_t in, uint32_t k, uint32_t pad, uint32_t stride) {
  const int64_t span = int64_t(in) + 2 * int64_t(pad) - int64_t(k);
  return span < 0 ? 0 : uint32_t(span / stride + 1);
}

void check_conv_args(const Conv2dArgs& a, const char* where) {
  require(a.stride >= 1, where, "stride must be >= 1");
  require(a.epilogue == Epilogue::none || a.epilogue == Epilogue::relu || a.epilogue == Epilogue::gelu, where,
          "unknown epilogue");
}

void check_out(const Tensor& out, const Shape& want, const Tensor& x, const char* where) {
  require_f32(out, where, "out");
  require(out.shape == want, where, "out must be f32" + gpu::shape_str(want) + ", got " + out.describe());
  require(!detail::overlaps(out, x), where, "out must not overlap x");
}

void check_bias(const Tensor* bias, uint32_t C, const Tensor& out, const char* where) {
  if (!bias) return;
  require(bias->dtype == DType::f32 && bias->numel() == int64_t(C), where,
          "bias must be f32 [" + std::to_string(C) + "], got " + bias->describe());
  require(!detail::overlaps(out, *bias), where, "out must not overlap bias");
}

template <class P>
void flat_dispatch(gpu::Recorder& rec, const char* shader, gpu::SpecConstants spec,
                   std::initializer_list<gpu::Arg> args, const P& push, uint64_t invocations, const char* where) {
  if (invocations == 0) return;
  detail::require_u32_elements(invocations, where, "the invocation count");
  spec.insert(spec.begin(), {"local_size_x", kWorkgroup});
  auto& p = rec.context().pipeline(shader, spec);
  const auto g = detail::flat_grid(detail::ceil_div(invocations, kWorkgroup), where);
  rec.dispatch(p, args, push, g.x, g.y, 1, where);
}

struct Im2colPush {
  uint32_t total, H, W, Cin, Ho, Wo, kw, stride, pad, K, row0;
  uint32_t kp4_magic, kp4_shift, kp4;
  uint32_t wo_magic, wo_shift, ho_magic, ho_shift;
  uint32_t cin_magic, cin_shift, kw_magic, kw_shift;
};

}  // namespace

void conv2d_nhwc(gpu::Recorder& rec, const Tensor& x, const Tensor& weight, const Tensor* bias, const Tensor& out,
                 Conv2dArgs args) {
  const char* where = "conv2d_nhwc";
  check_conv_args(args, where);
  require_f32(x, where, "x");
  require_f32(weight, where, "weight");
  const Map in = map_of(x, where, "x");
  require(weight.shape.size() == 4 && weight.shape[1] == int64_t(in.C) && weight.shape[2] >= 1 && weight.shape[3] >= 1,
          where, "weight must be [Cout, Cin = " + std::to_string(in.C) + ", kh, kw], got " + weight.describe());
  const uint32_t Cout = uint32_t(weight.shape[0]), kh = uint32_t(weight.shape[2]), kw = uint32_t(weight.shape[3]);
  const uint32_t Ho = out_size(in.H, kh, args.pad, args.stride), Wo = out_size(in.W, kw, args.pad, args.stride);
  check_out(out, {in.B, Ho, Wo, Cout}, x, where);
  check_bias(bias, Cout, out, where);
  const uint64_t M = uint64_t(in.B) * Ho * Wo;
  if (M == 0 || Cout == 0) return;
  const uint32_t K = in.C * kh * kw;

  GemmArgs g;
  g.N = Cout;
  g.epilogue = args.epilogue;
  if ((kh == 1 && kw == 1 && args.stride == 1 && args.pad == 0) || K == 0) {
    // A 1×1 convolution is a GEMM over the pixels; the weight [Cout, Cin, 1, 1] is B as it is. (With
    // Cin = 0 the GEMM reads nothing and writes epi(bias).)
    g.K = in.C;
    for (uint64_t r0 = 0; r0 < M; r0 += kGemmMaxRows) {
      g.M = uint32_t(std::min(kGemmMaxRows, M - r0));
      g.a_off = uint32_t(r0 * in.C);
      g.c_off = uint32_t(r0 * Cout);
      gemm_strided(rec, x, weight, bias, out, g);
    }
    return;
  }

  // The weight rearranged to the im2col column order, each row padded to Kp (a multiple of 4, so the GEMM
  // reads both operands as RGBA32F texels).
  const uint32_t Kp = (K + 3) / 4 * 4;
  Tensor wp = rec.scratch(DType::f32, {Cout, Kp});
  struct {
    uint32_t total, Cin, taps, K, Kp;
  } wpush{Cout * Kp, in.C, kh * kw, K, Kp};
  flat_dispatch(rec, "conv_weight_pack", {}, {gpu::in(weight), gpu::out(wp)}, wpush, uint64_t(Cout) * Kp,
                "conv2d_nhwc weight pack");

  uint64_t chunk = std::max<uint64_t>(256, kIm2colChunkBytes / (uint64_t(Kp) * 4) / 256 * 256);
  chunk = std::min({chunk, M, kGemmMaxRows});
  detail::require_u32_elements(chunk * Kp, where, "an im2col chunk");
  Tensor cols = rec.scratch(DType::f32, {int64_t(chunk), Kp});
  const bool vec4 = in.C % 4 == 0 && x.view.offset % 16 == 0;
  const auto kp4 = detail::fast_div(Kp / 4), wo = detail::fast_div(Wo), ho = detail::fast_div(Ho),
             cin = detail::fast_div(in.C), kwd = detail::fast_div(kw);
  g.K = Kp;
  for (uint64_t r0 = 0; r0 < M; r0 += chunk) {
    const uint32_t rows = uint32_t(std::min(chunk, M - r0));
    const Im2colPush ip{rows * (Kp / 4), in.H,     in.W,         in.C,      Ho,        Wo,       kw,       args.stride,
                        args.pad,        K,        uint32_t(r0), kp4.magic, kp4.shift, Kp / 4,   wo.magic, wo.shift,
                        ho.magic,        ho.shift, cin.magic,    cin.shift, kwd.magic, kwd.shift};
    flat_dispatch(rec, "im2col_nhwc", {{"VEC4", vec4 ? 1u : 0u}}, {gpu::in(x, vec4 ? 4 : 1), gpu::out(cols)}, ip,
                  uint64_t(rows) * (Kp / 4), "conv2d_nhwc im2col");
    g.M = rows;
    g.c_off = uint32_t(r0 * Cout);
    gemm_strided(rec, cols, wp, bias, out, g);
  }
}

void depthwise_conv2d_nhwc(gpu::Recorder& rec, const Tensor& x, const Tensor& weight, const Tensor* bias,
                           const Tensor& out, Conv2dArgs args) {
  const char* where = "depthwise_conv2d_nhwc";
  check_conv_args(args, where);
  require_f32(x, where, "x");
  require_f32(weight, where, "weight");
  const Map in = map_of(x, where, "x");
  require(weight.shape.size() == 4 && weight.shape[0] == int64_t(in.C) && weight.shape[1] == 1, where,
          "weight must be [C = " + std::to_string(in.C) + ", 1, kh, kw], got " + weight.describe());
  const uint32_t kh = uint32_t(weight.shape[2]), kw = uint32_t(weight.shape[3]);
  require(kh >= 1 && kh <= kMaxKernel && kw >= 1 && kw <= kMaxKernel && args.stride <= 4, where,
          "kernel sizes must be in [1, 7] and the stride in [1, 4], got " + std::to_string(kh) + "×" +
              std::to_string(kw) + " stride " + std::to_string(args.stride));
  const uint32_t Ho = out_size(in.H, kh, args.pad, args.stride), Wo = out_size(in.W, kw, args.pad, args.stride);
  check_out(out, {in.B, Ho, Wo, in.C}, x, where);
  check_bias(bias, in.C, out, where);
  const uint32_t cg = (in.C + 3) / 4, xb = (Wo + kDepthwisePixels - 1) / kDepthwisePixels;
  const uint64_t total = uint64_t(in.B) * Ho * xb * cg;
  if (total == 0) return;
  const bool vec4 = in.C % 4 == 0 && x.view.offset % 16 == 0;
  const auto cgd = detail::fast_div(cg), xbd = detail::fast_div(xb), hod = detail::fast_div(Ho);
  struct {
    uint32_t total, H, W, C, Ho, Wo, pad, cg, cg_magic, cg_shift, xb, xb_magic, xb_shift, ho_magic, ho_shift;
  } push{uint32_t(total), in.H,      in.W, in.C,      Ho,        Wo,        args.pad, cg,
         cgd.magic,       cgd.shift, xb,   xbd.magic, xbd.shift, hod.magic, hod.shift};
  // With texels, the weight is read from a transposed copy [kh·kw, C] (conv_weight_pack with Cout = 1 and
  // Cin = C writes exactly that), so that one RGBA fetch gives a tap's 4 channels.
  Tensor wt = weight;
  if (vec4) {
    wt = rec.scratch(DType::f32, {int64_t(kh) * kw, in.C});
    const uint32_t taps = kh * kw;
    struct {
      uint32_t total, Cin, taps, K, Kp;
    } wpush{in.C * taps, in.C, taps, in.C * taps, in.C * taps};
    flat_dispatch(rec, "conv_weight_pack", {}, {gpu::in(weight), gpu::out(wt)}, wpush, uint64_t(in.C) * taps,
                  "depthwise_conv2d_nhwc weight pack");
  }
  flat_dispatch(rec, "depthwise_conv_nhwc",
                {{"KH", kh},
                 {"KW", kw},
                 {"STRIDE", args.stride},
                 {"PX", kDepthwisePixels},
                 {"VEC4", vec4 ? 1u : 0u},
                 {"HAS_BIAS", bias ? 1u : 0u},
                 {"EPILOGUE", uint32_t(args.epilogue)}},
                {gpu::in(x, vec4 ? 4 : 1), gpu::in(wt, vec4 ? 4 : 1), gpu::in(bias ? *bias : weight), gpu::out(out)},
                push, total, where);
}

void conv_transpose2x2_nhwc(gpu::Recorder& rec, const Tensor& x, const Tensor& weight, const Tensor* bias,
                            const Tensor& out, Epilogue epilogue) {
  const char* where = "conv_transpose2x2_nhwc";
  check_conv_args({1, 0, epilogue}, where);
  require_f32(x, where, "x");
  require_f32(weight, where, "weight");
  const Map in = map_of(x, where, "x");
  require(weight.shape.size() == 4 && weight.shape[0] == int64_t(in.C) && weight.shape[2] == 2 && weight.shape[3] == 2,
          where, "weight must be [Cin = " + std::to_string(in.C) + ", Cout, 2, 2], got " + weight.describe());
  const uint32_t Cout = uint32_t(weight.shape[1]);
  check_out(out, {in.B, 2 * int64_t(in.H), 2 * int64_t(in.W), Cout}, x, where);
  check_bias(bias, Cout, out, where);
  if (out.numel() == 0) return;

  // packed[dy] is [2·Cout, Cin]: row dx·Cout + co holds w[:, co, dy, dx]; the bias is repeated for dx.
  Tensor wp = rec.scratch(DType::f32, {2, 2 * int64_t(Cout), in.C});
  Tensor bp = rec.scratch(DType::f32, {2 * int64_t(Cout)});
  const uint32_t weights = 4 * Cout * in.C;
  struct {
    uint32_t weights, Cin, Cout;
  } pp{weights, in.C, Cout};
  flat_dispatch(rec, "conv_transpose_pack", {{"HAS_BIAS", bias ? 1u : 0u}},
                {gpu::in(weight), gpu::in(bias ? *bias : weight), gpu::out(wp), gpu::out(bp)}, pp,
                uint64_t(weights) + (bias ? 2 * Cout : 0), "conv_transpose2x2_nhwc weight pack");

  // For one dy, input row (b, y) is a GEMM batch: its W pixels (rows, lda Cin) times packed[dy] give
  // out[b, 2y + dy, 2x .. 2x + 1, :] = 2·Cout contiguous values per pixel (ldc 2·Cout), batch stride 4·W·Cout.
  const uint64_t rows = uint64_t(in.B) * in.H;
  constexpr uint64_t kMaxBatch = 65535;  // the GEMM's batch is its grid's z
  GemmArgs g;
  g.M = in.W, g.N = 2 * Cout, g.K = in.C;
  g.lda = in.C, g.ldb = in.C, g.ldc = 2 * Cout;
  g.sa = in.W * in.C, g.sc = 4 * in.W * Cout;
  g.epilogue = epilogue;
  for (uint64_t r0 = 0; r0 < rows; r0 += kMaxBatch) {
    g.batch = uint32_t(std::min(kMaxBatch, rows - r0));
    for (uint32_t dy = 0; dy < 2; ++dy) {
      g.a_off = uint32_t(r0 * g.sa);
      g.b_off = dy * 2 * Cout * in.C;
      g.c_off = uint32_t(r0 * g.sc + dy * 2 * in.W * Cout);
      gemm_strided(rec, x, wp, bias ? &bp : nullptr, out, g);
    }
  }
}

}  // namespace esam::ops
