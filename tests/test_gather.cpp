// Row gather/scatter vs the naive reference (exact): odd shapes on both paths, out-of-range indices,
// higher-rank rows, the grid split, errors. Scatter is tested with unique indices only (its contract).
#include <algorithm>
#include <numeric>
#include <random>

#include "esam/ops/gather.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/gather_ref.h"

using namespace esam;
using gpu::DType;

namespace {

// Indices in [-3, rows + 3): some rows repeat, some are out of range on either side.
std::vector<int32_t> random_index(size_t n, uint32_t rows, uint32_t seed) {
  auto u = test::random_uints(n, seed, 0, rows + 5);
  std::vector<int32_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = int32_t(u[i]) - 3;
  return v;
}

// n unique targets in [0, rows), with every 7th replaced by an out-of-range index (skipped).
std::vector<int32_t> unique_index(size_t n, uint32_t rows, uint32_t seed) {
  std::vector<int32_t> v(rows);
  std::iota(v.begin(), v.end(), 0);
  std::shuffle(v.begin(), v.end(), std::mt19937(seed));
  v.resize(n);
  for (size_t i = 0; i < n; i += 7) v[i] = i % 2 ? -1 - int32_t(i) : int32_t(rows + i);
  return v;
}

std::string shape(uint32_t rows, uint32_t n, uint32_t C) {
  return "rows=" + std::to_string(rows) + " n=" + std::to_string(n) + " C=" + std::to_string(C);
}

void run_gather(uint32_t rows, uint32_t n, gpu::Shape row_shape, uint32_t seed) {
  uint32_t C = 1;
  for (auto d : row_shape) C *= uint32_t(d);
  auto src = test::random_floats(size_t(rows) * C, seed);
  auto idx = random_index(n, rows, seed + 1);
  gpu::Shape ss{rows}, os{n};
  ss.insert(ss.end(), row_shape.begin(), row_shape.end());
  os.insert(os.end(), row_shape.begin(), row_shape.end());
  auto S = test::upload(DType::f32, ss, src);
  auto I = test::upload(DType::i32, {n}, idx);
  auto O = test::upload(DType::f32, os, test::random_floats(size_t(n) * C, seed + 2));  // must be overwritten
  gpu::Recorder rec(test::ctx());
  ops::gather_rows(rec, S, I, O);
  rec.run();
  test::expect_equal(test::download<float>(O), ref::gather_rows(src, rows, C, idx), "gather " + shape(rows, n, C));
}

void run_scatter(uint32_t rows, uint32_t n, uint32_t C, uint32_t seed) {
  auto src = test::random_floats(size_t(n) * C, seed);
  auto idx = unique_index(n, rows, seed + 1);
  auto init = test::random_floats(size_t(rows) * C, seed + 2);  // rows not written keep these
  auto S = test::upload(DType::f32, {n, C}, src);
  auto I = test::upload(DType::i32, {n}, idx);
  auto O = test::upload(DType::f32, {rows, C}, init);
  gpu::Recorder rec(test::ctx());
  ops::scatter_rows(rec, S, I, O);
  rec.run();
  test::expect_equal(test::download<float>(O), ref::scatter_rows(src, C, idx, init), "scatter " + shape(rows, n, C));
}

}  // namespace

TEST(KernelGather, GatherOddShapes) {
  uint32_t seed = 1;
  for (uint32_t rows : {0u, 1u, 7u, 61u})
    for (uint32_t n : {0u, 1u, 5u, 67u, 257u})
      for (uint32_t C : {1u, 3u, 4u, 13u, 64u, 67u}) run_gather(rows, n, {C}, seed += 3);
}

TEST(KernelGather, GatherHigherRankRows) {
  run_gather(31, 67, {3, 5}, 400);  // rows of 15 elements (scalar path)
  run_gather(31, 67, {2, 8}, 401);  // rows of 16 elements (RGBA32F path)
  run_gather(31, 67, {}, 402);      // rank-1 source: rows of one element
}

TEST(KernelGather, ScatterUniqueOddShapes) {
  uint32_t seed = 500;
  for (uint32_t rows : {1u, 7u, 61u, 300u})
    for (uint32_t n : {0u, 1u, 5u, 61u})
      for (uint32_t C : {1u, 3u, 4u, 13u, 64u, 67u})
        if (n <= rows) run_scatter(rows, n, C, seed += 3);
}

TEST(KernelGather, GridSplitBeyond65535Groups) {
  run_gather(1000, 5592406, {3}, 600);  // 16777218 output elements > 65535 groups x 256
}

TEST(KernelGather, ShapeErrorsAreClear) {
  auto S = test::arena().tensor(DType::f32, {4, 8});
  auto O = test::arena().tensor(DType::f32, {3, 7});
  auto O8 = test::arena().tensor(DType::f32, {3, 8});
  auto I = test::arena().tensor(DType::i32, {3});
  auto U = test::arena().tensor(DType::u32, {3});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::gather_rows(rec, S, I, O); }, "same dims after dim 0");
  test::expect_error([&] { ops::gather_rows(rec, S, U, O8); }, "idx must be i32");
  test::expect_error([&] { ops::scatter_rows(rec, S, I, O8); }, "one entry per row of src f32[4, 8]");
}
