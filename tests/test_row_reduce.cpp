// Row reductions vs the naive reference: odd shapes on both paths and every lane count, ties (first
// index wins), NaN and −∞ rows, the grid split, errors.
#include <cmath>

#include "esam/ops/row_reduce.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/rows_ref.h"

using namespace esam;
using gpu::DType;

namespace {

const uint32_t kCols[] = {1, 2, 3, 5, 7, 13, 31, 61, 67, 127, 257, 1031, 4, 64, 256, 1028, 4100};

// Sums: non-finite reference values (NaN, ±∞ rows) must match in kind, the rest to 1e-6 normalised.
void expect_sums(const std::vector<float>& got, const std::vector<double>& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  std::vector<float> g;
  std::vector<double> w;
  for (size_t i = 0; i < got.size(); ++i) {
    if (std::isfinite(want[i])) {
      g.push_back(got[i]), w.push_back(want[i]);
    } else if (std::isnan(want[i])) {
      EXPECT_TRUE(std::isnan(got[i])) << what << " row " << i << " got " << got[i];
    } else {
      EXPECT_EQ(double(got[i]), want[i]) << what << " row " << i;
    }
  }
  test::expect_close(g, w, 1e-6, what);
}

// Runs all three reductions on x [rows, C] and checks them (sum to 1e-6, max and argmax exactly).
void check_all(const std::vector<float>& x, uint32_t rows, uint32_t C, const std::string& what) {
  auto X = test::upload(DType::f32, {rows, C}, x);
  auto S = test::arena().tensor(DType::f32, {rows});
  auto M = test::arena().tensor(DType::f32, {rows});
  auto A = test::arena().tensor(DType::u32, {rows});
  gpu::Recorder rec(test::ctx());
  ops::reduce_rows(rec, ops::RowReduce::sum, X, S);
  ops::reduce_rows(rec, ops::RowReduce::max, X, M);
  ops::reduce_rows(rec, ops::RowReduce::argmax, X, A);
  rec.run();
  expect_sums(test::download<float>(S), ref::row_sum(x, rows, C), what + " sum");
  auto mx = ref::row_max(x, rows, C);
  auto got_max = test::download<float>(M);
  for (size_t r = 0; r < rows; ++r)  // NaN has many bit patterns: compare NaN-ness, the rest exactly
    if (std::isnan(mx[r]) && std::isnan(got_max[r])) got_max[r] = float(mx[r]);
  test::expect_equal(got_max, std::vector<float>(mx.begin(), mx.end()), what + " max");
  test::expect_equal(test::download<uint32_t>(A), ref::row_argmax(x, rows, C), what + " argmax");
}

std::string shape(uint32_t rows, uint32_t C) { return "rows=" + std::to_string(rows) + " C=" + std::to_string(C); }

}  // namespace

TEST(KernelRowReduce, OddShapes) {
  uint32_t seed = 1;
  for (uint32_t rows : {1u, 3u, 61u})
    for (uint32_t C : kCols) check_all(test::random_floats(size_t(rows) * C, seed += 3), rows, C, shape(rows, C));
}

TEST(KernelRowReduce, TiesTakeTheFirstIndex) {
  uint32_t seed = 50;
  for (uint32_t C : {7u, 64u, 1031u, 4100u}) {
    const uint32_t rows = 23;
    auto u = test::random_uints(size_t(rows) * C, seed += 3, 0, 3);  // four levels: many ties
    std::vector<float> x(u.begin(), u.end());
    check_all(x, rows, C, "ties " + shape(rows, C));
  }
}

TEST(KernelRowReduce, SumSurvivesCancellation) {
  // Each row carries ±1e6 pairs on top of values in [-1, 1]: a plain fp32 running sum loses the small
  // values next to 1e6 (ulp 0.0625) and misses by ~1e-3 relative; the compensated sum must not.
  uint32_t seed = 60;
  for (uint32_t C : {7u, 64u, 1031u, 1028u, 4100u}) {
    const uint32_t rows = 9;
    auto x = test::random_floats(size_t(rows) * C, seed += 3);
    auto pos = test::random_uints(size_t(rows) * 8, seed + 1, 0, C - 1);
    for (uint32_t r = 0; r < rows; ++r)
      for (uint32_t k = 0; k < 8; k += 2) {
        x[r * C + pos[r * 8 + k]] += 1e6f;
        x[r * C + pos[r * 8 + k + 1]] -= 1e6f;
      }
    check_all(x, rows, C, "cancellation " + shape(rows, C));
  }
}

TEST(KernelRowReduce, NaNAndInfinity) {
  for (uint32_t C : {5u, 8u, 1031u, 1028u}) {
    const uint32_t rows = 6;
    auto x = test::random_floats(size_t(rows) * C, 70 + C);
    x[1 * C + C / 2] = NAN;  // row 1: one NaN -> sum and max NaN, argmax its index
    x[2 * C + C - 1] = NAN;  // row 2: NaN last and first
    x[2 * C + 0] = NAN;
    for (uint32_t c = 0; c < C; ++c) x[3 * C + c] = -INFINITY;  // row 3: all −∞ -> max −∞, argmax 0
    x[4 * C + C / 3] = INFINITY;                                // row 4: +∞ wins
    check_all(x, rows, C, "nan/inf " + shape(rows, C));
  }
}

TEST(KernelRowReduce, EmptyRowsAndNoRows) {
  // No rows: nothing to do. Rows of C = 0: sum 0 (max/argmax refuse, see ShapeErrorsAreClear).
  check_all({}, 0, 5, "rows=0");
  auto X = test::arena().tensor(DType::f32, {5, 0});
  auto S = test::upload(DType::f32, {5}, std::vector<float>(5, 7.f));
  gpu::Recorder rec(test::ctx());
  ops::reduce_rows(rec, ops::RowReduce::sum, X, S);
  rec.run();
  test::expect_equal(test::download<float>(S), std::vector<float>(5, 0.f));
}

TEST(KernelRowReduce, GridSplitBeyond65535Groups) {
  const uint32_t rows = 65535u * 64u + 37u, C = 3;  // one lane per row, 64 rows per workgroup
  check_all(test::random_floats(size_t(rows) * C, 90), rows, C, shape(rows, C));
}

TEST(KernelRowReduce, ShapeErrorsAreClear) {
  auto X = test::arena().tensor(DType::f32, {4, 8});
  auto E = test::arena().tensor(DType::f32, {4, 0});
  auto F = test::arena().tensor(DType::f32, {4});
  auto U = test::arena().tensor(DType::u32, {4});
  auto F5 = test::arena().tensor(DType::f32, {5});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::reduce_rows(rec, ops::RowReduce::argmax, X, F); }, "out must be u32 with 4 elements");
  test::expect_error([&] { ops::reduce_rows(rec, ops::RowReduce::sum, X, F5); }, "rows of x f32[4, 8]");
  test::expect_error([&] { ops::reduce_rows(rec, ops::RowReduce::max, E, F); }, "empty rows");
  test::expect_error([&] { ops::reduce_rows(rec, ops::RowReduce::argmax, E, U); }, "empty rows");
}
