// Row softmax vs the naive reference: odd shapes on both paths and every lane count, random and fully
// masked rows (masked entries hold huge values and NaN that must be ignored), in place, grid split.
#include <cmath>

#include "esam/ops/softmax.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/rows_ref.h"

using namespace esam;
using gpu::DType;

namespace {

const uint32_t kCols[] = {1, 2, 3, 5, 7, 13, 31, 61, 67, 127, 257, 1031, 4, 64, 256, 1028, 4100};

// Masks about a third of the entries, every entry of rows 0 and 5, and poisons the masked logits.
std::vector<uint8_t> make_mask(std::vector<float>& x, uint32_t rows, uint32_t C, uint32_t seed) {
  auto u = test::random_uints(size_t(rows) * C, seed, 0, 2);
  std::vector<uint8_t> m(u.size());
  for (size_t i = 0; i < m.size(); ++i) {
    const size_t r = i / C;
    m[i] = (u[i] == 0 || r == 0 || r == 5) ? uint8_t(1 + u[i]) : 0;
    if (m[i]) x[i] = i % 2 ? 1e30f : NAN;
  }
  return m;
}

void run_softmax(uint32_t rows, uint32_t C, bool masked, uint32_t seed) {
  auto x = test::random_floats(size_t(rows) * C, seed, -8.f, 8.f);
  std::vector<uint8_t> mask;
  if (masked) mask = make_mask(x, rows, C, seed + 1);
  auto X = test::upload(DType::f32, {rows, C}, x);
  auto M = test::upload(DType::u8, {rows, C}, masked ? mask : std::vector<uint8_t>(x.size()));
  auto Y = test::arena().tensor(DType::f32, {rows, C});
  gpu::Recorder rec(test::ctx());
  ops::softmax_rows(rec, X, masked ? &M : nullptr, Y);
  rec.run();
  auto got = test::download<float>(Y);
  const std::string what = "rows=" + std::to_string(rows) + " C=" + std::to_string(C) + (masked ? " masked" : "");
  test::expect_close(got, ref::softmax(x, rows, C, masked ? &mask : nullptr), 1e-6, what);
  if (masked) {  // exact zeros where masked (fully masked rows included)
    size_t nonzero = 0;
    for (size_t i = 0; i < got.size(); ++i) nonzero += mask[i] && got[i] != 0.f;
    EXPECT_EQ(nonzero, 0u) << what;
  }
}

}  // namespace

TEST(KernelSoftmax, OddShapes) {
  uint32_t seed = 1;
  for (uint32_t rows : {0u, 1u, 3u, 61u})
    for (uint32_t C : kCols) run_softmax(rows, C, false, seed += 3);
}

TEST(KernelSoftmax, MaskedAndFullyMaskedRows) {
  uint32_t seed = 100;
  for (uint32_t rows : {1u, 7u, 61u})
    for (uint32_t C : kCols) run_softmax(rows, C, true, seed += 3);
}

TEST(KernelSoftmax, MinusInfinityLogits) {
  // Unmasked −∞ logits get 0; a row of only −∞ counts as fully masked and gives zeros.
  const uint32_t rows = 3, C = 5;
  const float inf = INFINITY;
  std::vector<float> x = {-inf, 1.f, 2.f, -inf, 0.5f, -inf, -inf, -inf, -inf, -inf, 3.f, -inf, -1.f, -2.f, 0.f};
  auto X = test::upload(DType::f32, {rows, C}, x);
  auto Y = test::arena().tensor(DType::f32, {rows, C});
  gpu::Recorder rec(test::ctx());
  ops::softmax_rows(rec, X, nullptr, Y);
  rec.run();
  test::expect_close(test::download<float>(Y), ref::softmax(x, rows, C, nullptr));
}

TEST(KernelSoftmax, NaNLogitPoisonsItsRow) {
  for (uint32_t C : {7u, 8u}) {  // both paths
    const uint32_t rows = 2;
    auto x = test::random_floats(size_t(rows) * C, 150 + C);
    x[C + 3] = NAN;  // row 1
    std::vector<uint8_t> mask(x.size(), 0);
    mask[C + 1] = 1;
    auto X = test::upload(DType::f32, {rows, C}, x);
    auto M = test::upload(DType::u8, {rows, C}, mask);
    auto Y = test::arena().tensor(DType::f32, {rows, C});
    gpu::Recorder rec(test::ctx());
    ops::softmax_rows(rec, X, &M, Y);
    rec.run();
    auto got = test::download<float>(Y);
    auto row0 = ref::softmax(std::vector<float>(x.begin(), x.begin() + C), 1, C, nullptr);
    test::expect_close(std::vector<float>(got.begin(), got.begin() + C), row0, 1e-6, "row 0");
    for (uint32_t c = 0; c < C; ++c) {
      if (c == 1)
        EXPECT_EQ(got[C + c], 0.f) << "masked entry, C=" << C;
      else
        EXPECT_TRUE(std::isnan(got[C + c])) << "entry " << c << " C=" << C << " got " << got[C + c];
    }
  }
}

TEST(KernelSoftmax, InPlace) {
  for (uint32_t C : {67u, 1028u}) {
    const uint32_t rows = 9;
    auto x = test::random_floats(size_t(rows) * C, 200 + C, -8.f, 8.f);
    auto X = test::upload(DType::f32, {rows, C}, x);
    gpu::Recorder rec(test::ctx());
    ops::softmax_rows(rec, X, nullptr, X);
    rec.run();
    test::expect_close(test::download<float>(X), ref::softmax(x, rows, C, nullptr));
  }
}

TEST(KernelSoftmax, GridSplitBeyond65535Groups) {
  run_softmax(65535u * 64u + 37u, 2, true, 300);  // one lane per row, 64 rows per workgroup
}

TEST(KernelSoftmax, ShapeErrorsAreClear) {
  auto X = test::arena().tensor(DType::f32, {4, 8});
  auto M = test::arena().tensor(DType::u32, {4, 8});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::softmax_rows(rec, X, &M, X); },
                     "mask must be u8 with the shape of x f32[4, 8], got u32[4, 8]");
}
