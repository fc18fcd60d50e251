// LayerNorm vs the naive reference: odd shapes covering every lane count and both texel paths, optional
// affine, rows with a large common offset (the reason for the two-pass variance), in place, grid split.
#include "esam/ops/layernorm.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/rows_ref.h"

using namespace esam;
using gpu::DType;

namespace {

// C values: odd ones (scalar path) and multiples of 4 (RGBA32F path), up to 64 lanes per row.
const uint32_t kCols[] = {1, 2, 3, 5, 7, 13, 31, 61, 67, 127, 257, 1031, 4, 64, 256, 1028, 4100};

void run_layer_norm(uint32_t rows, uint32_t C, bool gamma, bool beta, float eps, uint32_t seed, float offset = 0.f) {
  auto x = test::random_floats(size_t(rows) * C, seed, offset - 1.f, offset + 1.f);
  auto g = test::random_floats(C, seed + 1, 0.5f, 1.5f), b = test::random_floats(C, seed + 2);
  auto X = test::upload(DType::f32, {rows, C}, x);
  auto G = test::upload(DType::f32, {C}, g), B = test::upload(DType::f32, {C}, b);
  auto Y = test::arena().tensor(DType::f32, {rows, C});
  gpu::Recorder rec(test::ctx());
  ops::layer_norm(rec, X, gamma ? &G : nullptr, beta ? &B : nullptr, Y, eps);
  rec.run();
  auto want = ref::layer_norm(x, rows, C, gamma ? &g : nullptr, beta ? &b : nullptr, eps);
  test::expect_close(test::download<float>(Y), want, 1e-6,
                     "rows=" + std::to_string(rows) + " C=" + std::to_string(C) + " offset=" + std::to_string(offset));
}

}  // namespace

TEST(KernelLayerNorm, OddShapesWithAffine) {
  uint32_t seed = 1;
  for (uint32_t rows : {0u, 1u, 3u, 61u})
    for (uint32_t C : kCols) run_layer_norm(rows, C, true, true, 1e-5f, seed += 3);
}

TEST(KernelLayerNorm, OptionalAffineAndEps) {
  run_layer_norm(29, 67, false, false, 1e-5f, 50);
  run_layer_norm(29, 64, true, false, 1e-5f, 51);
  run_layer_norm(29, 67, false, true, 1e-3f, 52);
  run_layer_norm(29, 1031, false, false, 0.f, 53);
}

TEST(KernelLayerNorm, LargeCommonOffset) {
  // x = 1000 ± 1: a one-pass E[x²] − E[x]² in fp32 loses every digit here.
  for (uint32_t C : {3u, 67u, 1031u, 64u, 1028u}) run_layer_norm(13, C, true, true, 1e-5f, 60 + C, 1000.f);
}

TEST(KernelLayerNorm, InPlace) {
  for (uint32_t C : {67u, 256u}) {
    const uint32_t rows = 17;
    auto x = test::random_floats(size_t(rows) * C, 70 + C);
    auto X = test::upload(DType::f32, {rows, C}, x);
    gpu::Recorder rec(test::ctx());
    ops::layer_norm(rec, X, nullptr, nullptr, X);
    rec.run();
    test::expect_close(test::download<float>(X), ref::layer_norm(x, rows, C, nullptr, nullptr, 1e-5));
  }
}

TEST(KernelLayerNorm, GridSplitBeyond65535Groups) {
  const uint32_t rows = 65535u * 64u + 37u, C = 2;  // one lane per row, 64 rows per workgroup
  run_layer_norm(rows, C, true, true, 1e-5f, 80);
}

TEST(KernelLayerNorm, ShapeErrorsAreClear) {
  auto X = test::arena().tensor(DType::f32, {4, 8});
  auto G = test::arena().tensor(DType::f32, {7});
  auto Y = test::arena().tensor(DType::f32, {8, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::layer_norm(rec, X, &G, nullptr, X); }, "gamma f32[7] must be f32 with C = 8");
  test::expect_error([&] { ops::layer_norm(rec, X, nullptr, nullptr, Y); }, "shape of x f32[4, 8]");
}
