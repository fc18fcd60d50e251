// add_broadcast vs the reference (exact: one float addition per element): per-channel and per-block
// repeats, both texel paths, in place, errors.
#include "esam/ops/broadcast.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/window_ref.h"

using namespace esam;
using gpu::DType;

namespace {

void run_broadcast(gpu::Shape shape, gpu::Shape bshape, bool in_place, uint32_t seed) {
  int64_t n = 1, nb = 1;
  for (auto d : shape) n *= d;
  for (auto d : bshape) nb *= d;
  auto a = test::random_floats(size_t(n), seed), b = test::random_floats(size_t(nb), seed + 1);
  auto A = test::upload(DType::f32, shape, a);
  auto B = test::upload(DType::f32, bshape, b);
  auto O = in_place ? A : test::arena().tensor(DType::f32, shape);
  gpu::Recorder rec(test::ctx());
  ops::add_broadcast(rec, A, B, O);
  rec.run();
  test::expect_equal(test::download<float>(O), ref::add_broadcast(a, b), "a " + A.describe() + " b " + B.describe());
}

}  // namespace

TEST(KernelBroadcast, RepeatsOverLeadingBlocks) {
  run_broadcast({5, 7, 16}, {7, 16}, false, 1);  // positional encoding added to every prompt's tokens
  run_broadcast({9, 11, 32}, {32}, false, 2);    // a per-channel embedding added to every pixel
  run_broadcast({3, 13, 5}, {13, 5}, false, 3);  // scalar path
  run_broadcast({7, 3}, {1}, false, 4);
  run_broadcast({6, 10}, {6, 10}, false, 5);
  run_broadcast({4, 7, 12}, {12}, true, 6);  // in place
  run_broadcast({0, 4}, {4}, false, 7);      // empty
}

TEST(KernelBroadcast, ArgumentErrorsAreClear) {
  auto A = test::arena().tensor(DType::f32, {4, 6});
  auto B = test::arena().tensor(DType::f32, {5});
  auto O = test::arena().tensor(DType::f32, {6, 4});
  auto I = test::arena().tensor(DType::i32, {6});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::add_broadcast(rec, A, B, A); }, "must be a multiple of b.numel() = 5");
  test::expect_error([&] { ops::add_broadcast(rec, A, A, O); }, "must have the shape of a");
  test::expect_error([&] { ops::add_broadcast(rec, A, I, A); }, "b must be f32");
  test::expect_error([&] { ops::add_broadcast(rec, A, A, A); }, "out must not overlap b");
}
