// Segment reductions vs the naive reference: odd shapes (C = 1, C not a multiple of 4, S = 1), empty
// segments, out-of-range ids, long segments, bit-identical reruns, empty inputs and argument errors.
#include <cstring>

#include "esam/ops/segment.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/segment_ref.h"

using namespace esam;
using gpu::DType;

namespace {

constexpr ops::SegmentOp kOps[] = {ops::SegmentOp::sum, ops::SegmentOp::mean, ops::SegmentOp::max};

struct Case {
  uint32_t N, C, S;
};

std::string describe(const Case& c, ops::SegmentOp op) {
  return "N=" + std::to_string(c.N) + " C=" + std::to_string(c.C) + " S=" + std::to_string(c.S) +
         " op=" + std::to_string(uint32_t(op));
}

// Runs the op on the GPU and returns out (optionally through a 1-D layout when C == 1).
std::vector<float> run(const std::vector<float>& values, const std::vector<uint32_t>& ids, DType id_dtype,
                       const Case& c, ops::SegmentOp op, bool one_dim = false) {
  auto v = one_dim ? test::upload(DType::f32, {c.N}, values) : test::upload(DType::f32, {c.N, c.C}, values);
  auto id = test::upload(id_dtype, {c.N}, ids);
  auto out = one_dim ? test::arena().tensor(DType::f32, {c.S}) : test::arena().tensor(DType::f32, {c.S, c.C});
  gpu::Recorder rec(test::ctx());
  ops::segment_reduce(rec, v, id, out, op);
  rec.run();
  return test::download<float>(out);
}

void check(const Case& c, uint32_t seed, DType id_dtype = DType::u32, bool one_dim = false) {
  auto values = test::random_floats(size_t(c.N) * c.C, seed, -2.f, 3.f);
  auto ids = test::random_uints(c.N, seed + 1, 0, c.S ? c.S - 1 : 0);
  std::vector<int64_t> ids64(ids.begin(), ids.end());
  for (auto op : kOps)
    test::expect_close(run(values, ids, id_dtype, c, op, one_dim),
                       ref::segment_reduce(values, ids64, c.C, c.S, uint32_t(op)), 1e-6, describe(c, op));
}

}  // namespace

TEST(KernelSegment, OddShapesAllOps) {
  const Case cases[] = {{1, 1, 1},     {2, 3, 1},       {13, 3, 5},      {1031, 7, 61}, {5003, 4, 257},
                        {20011, 5, 1}, {3001, 8, 2999}, {4099, 13, 127}, {61, 2, 1031}};
  uint32_t seed = 200;
  for (const Case& c : cases) check(c, seed += 2);
}

TEST(KernelSegment, ColumnVectorAndSignedIds) {
  check({10007, 1, 67}, 220, DType::i32);
  check({10007, 1, 67}, 222, DType::u32, /*one_dim=*/true);
}

TEST(KernelSegment, EmptySegmentsAreZero) {
  // Only even segments receive rows; the odd ones (and the tail past the largest id) must be exactly 0.
  const Case c{3001, 6, 101};
  auto values = test::random_floats(size_t(c.N) * c.C, 230, 1.f, 2.f);  // positive, so max of nothing != 0 by accident
  auto ids = test::random_uints(c.N, 231, 0, 40);
  for (auto& i : ids) i *= 2;
  std::vector<int64_t> ids64(ids.begin(), ids.end());
  for (auto op : kOps) {
    auto got = run(values, ids, DType::u32, c, op);
    test::expect_close(got, ref::segment_reduce(values, ids64, c.C, c.S, uint32_t(op)), 1e-6, describe(c, op));
    for (uint32_t s = 1; s < c.S; s += 2)
      for (uint32_t k = 0; k < c.C; ++k) ASSERT_EQ(got[s * c.C + k], 0.f) << describe(c, op) << " segment " << s;
  }
}

TEST(KernelSegment, OutOfRangeIdsAreSkipped) {
  const Case c{7919, 5, 37};
  auto values = test::random_floats(size_t(c.N) * c.C, 240, -1.f, 1.f);
  auto ids = test::random_uints(c.N, 241, 0, c.S - 1);
  auto pick = test::random_uints(c.N, 242, 0, 9);
  std::vector<int32_t> bad = {-1, -7, int32_t(c.S), int32_t(c.S) + 1, 1 << 30, INT32_MIN};
  for (size_t i = 0; i < ids.size(); ++i)
    if (pick[i] < 3) ids[i] = uint32_t(bad[i % bad.size()]);
  std::vector<int64_t> ids64(c.N);
  for (size_t i = 0; i < ids.size(); ++i) ids64[i] = int32_t(ids[i]);
  for (auto op : kOps) {
    // Guard tensors around out: nothing may be written past either end of it.
    auto v = test::upload(DType::f32, {c.N, c.C}, values);
    auto id = test::upload(DType::i32, {c.N}, ids);
    auto before = test::upload(DType::f32, {64}, std::vector<float>(64, 777.f));
    auto out = test::arena().tensor(DType::f32, {c.S, c.C});
    auto after = test::upload(DType::f32, {4096}, std::vector<float>(4096, 777.f));
    gpu::Recorder rec(test::ctx());
    ops::segment_reduce(rec, v, id, out, op);
    rec.run();
    test::expect_close(test::download<float>(out), ref::segment_reduce(values, ids64, c.C, c.S, uint32_t(op)), 1e-6,
                       describe(c, op));
    for (float g : test::download<float>(before)) ASSERT_EQ(g, 777.f);
    for (float g : test::download<float>(after)) ASSERT_EQ(g, 777.f);
  }
}

TEST(KernelSegment, LongSegmentsStayAccurate) {
  // One segment of 60k rows: a plain fp32 running sum would drift past 1e-6 here.
  check({60013, 3, 1}, 250);
  check({60013, 4, 2}, 252);
}

TEST(KernelSegment, BitIdenticalAcrossRuns) {
  const Case c{30011, 6, 499};
  auto values = test::random_floats(size_t(c.N) * c.C, 260, -1e3f, 1e3f);
  auto ids = test::random_uints(c.N, 261, 0, c.S - 1);
  for (auto op : kOps) {
    auto a = run(values, ids, DType::u32, c, op);
    auto b = run(values, ids, DType::u32, c, op);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(float)), 0) << describe(c, op);
  }
}

TEST(KernelSegment, EmptyInputs) {
  for (auto op : kOps) {
    // No rows: every segment is empty and must read 0 (out starts as garbage).
    auto v = test::arena().tensor(DType::f32, {0, 3});
    auto id = test::arena().tensor(DType::i32, {0});
    auto out = test::upload(DType::f32, {5, 3}, std::vector<float>(15, 9.f));
    auto none = test::arena().tensor(DType::f32, {0, 3});
    auto v2 = test::upload(DType::f32, {4, 3}, test::random_floats(12, 270));
    auto id2 = test::upload(DType::u32, {4}, std::vector<uint32_t>{0, 1, 2, 3});
    gpu::Recorder rec(test::ctx());
    ops::segment_reduce(rec, v, id, out, op);
    ops::segment_reduce(rec, v2, id2, none, op);  // S = 0: nothing to write
    rec.run();
    for (float x : test::download<float>(out)) ASSERT_EQ(x, 0.f);
  }
}

TEST(KernelSegment, ArgumentErrorsAreClear) {
  auto v = test::arena().tensor(DType::f32, {10, 3});
  auto id = test::arena().tensor(DType::i32, {10});
  auto id9 = test::arena().tensor(DType::i32, {9});
  auto idf = test::arena().tensor(DType::f32, {10});
  auto out = test::arena().tensor(DType::f32, {4, 3});
  auto out4 = test::arena().tensor(DType::f32, {4, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::segment_reduce(rec, v, id9, out, ops::SegmentOp::sum); }, "one id per row");
  test::expect_error([&] { ops::segment_reduce(rec, v, idf, out, ops::SegmentOp::sum); }, "i32 or u32");
  test::expect_error([&] { ops::segment_reduce(rec, v, id, out4, ops::SegmentOp::sum); }, "number of columns");
  test::expect_error([&] { ops::segment_reduce(rec, v, id, v, ops::SegmentOp::max); }, "overlap");
}
