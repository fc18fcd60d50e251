// GEMM kernel vs the naive reference: odd sizes, both texel paths, every epilogue, batched/strided.
#include <cstring>
#include "esam/error.h"
#include "esam/ops/gemm.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/gemm_ref.h"

using namespace esam;
using gpu::DType;

namespace {

void run_gemm(uint32_t M, uint32_t N, uint32_t K, ops::Epilogue epi, bool with_bias, uint32_t seed) {
  auto a = test::random_floats(size_t(M) * K, seed);
  auto b = test::random_floats(size_t(N) * K, seed + 1);
  auto bias = test::random_floats(N, seed + 2);
  auto A = test::upload(DType::f32, {M, K}, a);
  auto B = test::upload(DType::f32, {N, K}, b);
  auto Bias = test::upload(DType::f32, {N}, bias);
  auto C = test::arena().tensor(DType::f32, {M, N});
  gpu::Recorder rec(test::ctx());
  ops::gemm(rec, A, B, with_bias ? &Bias : nullptr, C, epi);
  rec.run();
  auto want = ref::gemm(a, b, with_bias ? &bias : nullptr, M, N, K, uint32_t(epi));
  test::expect_close(test::download<float>(C), want, 1e-6,
                     "M=" + std::to_string(M) + " N=" + std::to_string(N) + " K=" + std::to_string(K));
}

}  // namespace

TEST(KernelGemm, OddSizesBothPaths) {
  const uint32_t sizes[][3] = {{1, 1, 1},     {1, 1, 4},     {3, 5, 7},     {17, 13, 8},  {31, 67, 99},
                               {64, 64, 64},  {61, 131, 36}, {257, 5, 12},  {2, 300, 13}, {33, 1, 0},
                               {70, 96, 40},  {45, 192, 9},  // N = 96, 192: 12-column blocks
                               {50, 160, 20}, {33, 320, 8},  {21, 480, 12}, {9, 960, 4},  {40, 64, 24},
                               {3, 32, 5},    {300, 4, 32},  {517, 8, 9},   {260, 6, 16}};  // N <= 8: lanes along M
  uint32_t seed = 1;
  for (auto& s : sizes) run_gemm(s[0], s[1], s[2], ops::Epilogue::none, true, seed += 3);
}

TEST(KernelGemm, TallProductsGoInRowChunks) {
  // More rows than one dispatch's grid covers (65535 workgroup rows): the op splits them.
  run_gemm(2100000, 9, 4, ops::Epilogue::relu, true, 11);
}

TEST(KernelGemm, EpiloguesWithAndWithoutBias) {
  for (auto epi : {ops::Epilogue::none, ops::Epilogue::relu, ops::Epilogue::gelu}) {
    run_gemm(37, 29, 20, epi, true, 100 + uint32_t(epi));
    run_gemm(37, 29, 21, epi, false, 200 + uint32_t(epi));
  }
}

TEST(KernelGemm, EmptyOutputIsANoOp) {
  run_gemm(0, 7, 8, ops::Epilogue::none, true, 5);
  run_gemm(7, 0, 8, ops::Epilogue::none, true, 6);
}

TEST(KernelGemm, BatchedStrided) {
  // Three batches of 19x23x(K=12 of a row stride 16), A and B with batch strides, C dense per batch.
  const uint32_t M = 19, N = 23, K = 12, lda = 16, ldb = 16, batch = 3;
  const uint32_t sa = M * lda + 4, sb = N * ldb;
  auto a = test::random_floats(size_t(batch) * sa, 7);
  auto b = test::random_floats(size_t(batch) * sb, 8);
  auto A = test::upload(DType::f32, {int64_t(a.size())}, a);
  auto B = test::upload(DType::f32, {int64_t(b.size())}, b);
  auto C = test::arena().tensor(DType::f32, {batch, M, N});
  gpu::Recorder rec(test::ctx());
  ops::GemmArgs g;
  g.M = M, g.N = N, g.K = K, g.lda = lda, g.ldb = ldb, g.batch = batch, g.sa = sa, g.sb = sb, g.sc = M * N;
  g.epilogue = ops::Epilogue::relu;
  ops::gemm_strided(rec, A, B, nullptr, C, g);
  rec.run();
  auto want = ref::gemm(a, b, nullptr, M, N, K, 1, batch, lda, ldb, sa, sb);
  test::expect_close(test::download<float>(C), want);
}

TEST(KernelGemm, ShapeMismatchIsAClearError) {
  auto A = test::arena().tensor(DType::f32, {4, 8});
  auto B = test::arena().tensor(DType::f32, {5, 7});
  auto C = test::arena().tensor(DType::f32, {4, 5});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::gemm(rec, A, B, nullptr, C); }, "shape mismatch");
}

TEST(KernelGemm, OverlongKIsRefusedOnCpuDrivers) {
  const auto& caps = test::ctx().caps();
  if (!caps.loop_budget) GTEST_SKIP() << "only CPU drivers limit loops";
  const int64_t K = 4 * int64_t(caps.loop_budget);
  auto A = test::arena().tensor(DType::f32, {1, K});
  auto C = test::arena().tensor(DType::f32, {1, 1});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::gemm(rec, A, A, nullptr, C); }, std::to_string(caps.max_loop_iterations));
}

// varying_n takes one fixed column block for every N (no pipeline per N) and gives the same bits as the
// block chosen for each N, and the reference's values.
TEST(KernelGemm, VaryingNUsesOnePipelineAndTheSameBits) {
  auto& ctx = test::ctx();
  for (uint32_t N : {1u, 5u, 9u, 37u, 64u, 100u, 161u}) {
    const uint32_t M = 23, K = 44;
    auto a = test::random_floats(size_t(M) * K, 11 + N), b = test::random_floats(size_t(N) * K, 12 + N);
    auto A = test::upload(DType::f32, {M, K}, a);
    auto B = test::upload(DType::f32, {N, K}, b);
    auto fixed = test::arena().tensor(DType::f32, {M, N}), chosen = test::arena().tensor(DType::f32, {M, N});
    gpu::Recorder rec(ctx);
    ops::gemm(rec, A, B, nullptr, fixed, ops::Epilogue::none, /*varying_n=*/true);
    ops::gemm(rec, A, B, nullptr, chosen);
    rec.run();
    const auto f = test::download<float>(fixed), c = test::download<float>(chosen);
    ASSERT_EQ(f.size(), c.size());
    EXPECT_EQ(std::memcmp(f.data(), c.data(), f.size() * sizeof(float)), 0) << "N=" << N;
    test::expect_close(f, ref::gemm(a, b, nullptr, M, N, K, 0), 1e-6, "varying N=" + std::to_string(N));
  }
  // Of the gemm pipelines for this product's flags, one has the varying-N block (the per-N choices add theirs).
  size_t varying = 0;
  for (const auto& key : ctx.pipeline_keys())
    varying += key.rfind("gemm|", 0) == 0 && key.find("TM=16") != std::string::npos &&
               key.find("TN4=4") != std::string::npos && key.find("LANES_ON_M=0") != std::string::npos &&
               key.find("HAS_BIAS=0") != std::string::npos && key.find("EPILOGUE=0") != std::string::npos &&
               key.find("VEC4=1") != std::string::npos;
  EXPECT_EQ(varying, 1u);
}
