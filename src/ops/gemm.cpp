// Dense GEMM op: argument checks, variant choice (RGBA32F texel path when aligned) and dispatch.
#include "esam/ops/gemm.h"

#include <algorithm>

#include "esam/error.h"
#include "esam/gpu/context.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {
struct GemmPush {
  uint32_t M, N, K, lda, ldb, ldc, a_off, b_off, c_off, bias_off, sa, sb, sc;
};
// One subgroup-sized workgroup of 8 lanes, each with rows × 4·col4 columns of C. col4 is picked per N
// so that the last column block wastes few lanes (N = 64, 96, 160, 320, 480, … fit exactly); wider
// blocks fetch fewer texels per FMA, so among near-equal fits the widest of 4 or 5 wins. Every choice
// sums each output over k in the same order, so the results do not depend on it.
struct ColumnBlock {
  uint32_t lanes, col4, rows;
  bool lanes_on_m;  // N of at most 8 columns: the lanes take rows, one invocation all columns
};
ColumnBlock column_block(uint32_t N, bool varying_n, const gpu::KernelTuning& t) {
  constexpr uint32_t kBlockLanes = 8;
  ColumnBlock b{kBlockLanes, 1, 32, false};
  if (varying_n) {
    b.col4 = 4, b.rows = 16;  // the widest block, for any N
  } else if (N <= 8) {
    b.col4 = N <= 4 ? 1 : 2;
    b.lanes_on_m = true;
  } else {
    // Relative cost per useful column of each width (in 1/16, on lavapipe).
    constexpr struct { uint32_t col4, cost; } kWidths[] = {{4, 16}, {5, 17}, {3, 17}, {2, 18}, {1, 21}};
    uint64_t best = ~uint64_t(0);
    for (const auto& w : kWidths) {
      const uint64_t cols = uint64_t(kBlockLanes) * 4 * w.col4;
      const uint64_t cost = (N + cols - 1) / cols * cols * w.cost;
      if (cost < best) best = cost, b.col4 = w.col4;
    }
    b.rows = b.col4 >= 4 ? 16 : 32;  // keeps the accumulators at 64 to 80 vec4
  }
  if (t.gemm_lanes) b.lanes = t.gemm_lanes;
  if (t.gemm_col4) b.col4 = t.gemm_col4;
  if (t.gemm_rows) b.rows = t.gemm_rows;
  return b;
}

void check_extent(const Tensor& t, uint64_t last, const char* name) {
  require(t.dtype == DType::f32, "gemm", std::string(name) + " must be f32, got " + t.describe());
  require(last <= uint64_t(t.numel()), "gemm",
          std::string(name) + " " + t.describe() + " is too small for the requested GEMM (needs " +
              std::to_string(last) + " elements)");
}
}  // namespace

void gemm_strided(gpu::Recorder& rec, const Tensor& A, const Tensor& B, const Tensor* bias, const Tensor& C,
                  GemmArgs g) {
  if (g.lda == 0) g.lda = g.K;
  if (g.ldb == 0) g.ldb = g.K;
  if (g.ldc == 0) g.ldc = g.N;
  if (g.M == 0 || g.N == 0 || g.batch == 0) return;
  require(g.lda >= g.K && g.ldb >= g.K && g.ldc >= g.N, "gemm", "row strides must cover a row");
  const uint64_t nb = g.batch - 1;
  if (g.K > 0) {
    check_extent(A, g.a_off + nb * g.sa + uint64_t(g.M - 1) * g.lda + g.K, "A");
    check_extent(B, g.b_off + nb * g.sb + uint64_t(g.N - 1) * g.ldb + g.K, "B");
  }
  check_extent(C, g.c_off + nb * g.sc + uint64_t(g.M - 1) * g.ldc + g.N, "C");
  if (bias) check_extent(*bias, g.bias_off + uint64_t(g.N), "bias");

  const bool vec4 = g.K % 4 == 0 && g.lda % 4 == 0 && g.ldb % 4 == 0 && g.a_off % 4 == 0 && g.b_off % 4 == 0 &&
                    g.sa % 4 == 0 && g.sb % 4 == 0;
  auto& ctx = rec.context();
  // The device's loop limit per invocation (DeviceCaps::loop_budget): the K loop is the only loop of this kernel.
  const uint64_t k_iterations = vec4 ? g.K / 4 : g.K;
  require(ctx.caps().loops_below_budget(k_iterations), "gemm",
          "K = " + std::to_string(g.K) + " is too long for one pass on " + ctx.caps().name + " (" +
              ctx.caps().loop_limit_note() + "); split K into chunks and add the partial products");
  const ColumnBlock cb = column_block(g.N, g.varying_n, ctx.options().tuning);
  auto& p = ctx.pipeline("gemm", {{"local_size_x", cb.lanes},
                                  {"TM", cb.rows},
                                  {"EPILOGUE", uint32_t(g.epilogue)},
                                  {"HAS_BIAS", bias ? 1u : 0u},
                                  {"VEC4", vec4 ? 1u : 0u},
                                  {"TN4", cb.col4},
                                  {"LANES_ON_M", cb.lanes_on_m ? 1u : 0u}});
  const uint32_t comps = vec4 ? 4 : 1;
  const Tensor& bias_t = bias ? *bias : A;
  // K == 0: the product is empty and C = epilogue(bias); the kernel's loops simply do not run.
  // Workgroups along N and rows per workgroup row of the grid.
  const uint32_t col_groups = cb.lanes_on_m ? (g.N + 4 * cb.col4 - 1) / (4 * cb.col4)
                                            : (g.N + 4 * cb.col4 * cb.lanes - 1) / (4 * cb.col4 * cb.lanes);
  const uint32_t group_rows = cb.lanes_on_m ? cb.rows * cb.lanes : cb.rows;
  // The grid holds at most 65535 row groups: taller products go in row chunks.
  const uint32_t max_rows = 65535 * group_rows;
  for (uint32_t r0 = 0; r0 < g.M; r0 += max_rows) {
    const uint32_t rows = std::min(max_rows, g.M - r0);
    const uint32_t row_groups = (rows + group_rows - 1) / group_rows;
    const GemmPush push{
        rows,       g.N,  g.K,  g.lda, g.ldb, g.ldc, g.a_off + r0 * g.lda, g.b_off, g.c_off + r0 * g.ldc,
        g.bias_off, g.sa, g.sb, g.sc};
    rec.dispatch(p, {gpu::in(A, comps), gpu::in(B, comps), gpu::in(bias_t), gpu::out(C)}, push,
                 cb.lanes_on_m ? row_groups : col_groups, cb.lanes_on_m ? col_groups : row_groups, g.batch, "gemm");
  }
}

void gemm(gpu::Recorder& rec, const Tensor& A, const Tensor& B, const Tensor* bias, const Tensor& C, Epilogue epilogue,
          bool varying_n) {
  require(A.shape.size() == 2 && B.shape.size() == 2 && C.shape.size() == 2, "gemm",
          "expects 2-D A, B, C, got " + A.describe() + ", " + B.describe() + ", " + C.describe());
  require(A.shape[1] == B.shape[1] && C.shape[0] == A.shape[0] && C.shape[1] == B.shape[0], "gemm",
          "shape mismatch: A " + A.describe() + " · B " + B.describe() + "ᵀ -> C " + C.describe());
  require(!bias || bias->numel() == B.shape[0], "gemm",
          "bias must have N = " + std::to_string(B.shape[0]) + " elements");
  GemmArgs g;
  g.M = uint32_t(A.shape[0]);
  g.N = uint32_t(B.shape[0]);
  g.K = uint32_t(A.shape[1]);
  g.epilogue = epilogue;
  g.varying_n = varying_n;
  gemm_strided(rec, A, B, bias, C, g);
}

}  // namespace esam::ops
