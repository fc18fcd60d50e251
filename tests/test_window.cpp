// Window partition / reverse vs the reference (exact: pure index kernels): H, W not multiples of the
// window (zero padding), both texel paths, the residual (separate and in place), round trips, errors.
#include "esam/ops/window.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/window_ref.h"

using namespace esam;
using gpu::DType;

namespace {

uint32_t windows_of(uint32_t B, uint32_t H, uint32_t W, uint32_t win) {
  return B * ((H + win - 1) / win) * ((W + win - 1) / win);
}

void run_partition(uint32_t B, uint32_t H, uint32_t W, uint32_t C, uint32_t win, uint32_t seed) {
  auto x = test::random_floats(size_t(B) * H * W * C, seed);
  auto X = test::upload(DType::f32, {B, H, W, C}, x);
  const uint32_t nwin = windows_of(B, H, W, win);
  auto out = test::random_floats(size_t(nwin) * win * win * C, seed + 1);  // padded tokens must become 0
  auto O = test::upload(DType::f32, {nwin, win * win, C}, out);
  gpu::Recorder rec(test::ctx());
  ops::window_partition(rec, X, win, O);
  rec.run();
  test::expect_equal(test::download<float>(O), ref::window_partition(x, B, H, W, C, win),
                     "partition " + std::to_string(H) + "x" + std::to_string(W) + " C=" + std::to_string(C) +
                         " win=" + std::to_string(win));
}

void run_reverse(uint32_t B, uint32_t H, uint32_t W, uint32_t C, uint32_t win, int residual, uint32_t seed) {
  const uint32_t nwin = windows_of(B, H, W, win);
  auto w = test::random_floats(size_t(nwin) * win * win * C, seed);
  auto r = test::random_floats(size_t(B) * H * W * C, seed + 1);
  auto Wn = test::upload(DType::f32, {nwin, win * win, C}, w);
  auto R = test::upload(DType::f32, {B, H, W, C}, r);
  auto O = residual == 2 ? R : test::arena().tensor(DType::f32, {B, H, W, C});
  gpu::Recorder rec(test::ctx());
  ops::window_reverse(rec, Wn, win, residual ? &R : nullptr, O);
  rec.run();
  test::expect_equal(test::download<float>(O), ref::window_reverse(w, B, H, W, C, win, residual ? &r : nullptr),
                     "reverse " + std::to_string(H) + "x" + std::to_string(W) + " C=" + std::to_string(C) +
                         " win=" + std::to_string(win) + " residual=" + std::to_string(residual));
}

}  // namespace

TEST(KernelWindow, PartitionPadsWithZeros) {
  uint32_t seed = 1;
  for (uint32_t C : {8u, 12u, 5u, 1u})
    for (auto hw : {std::pair{14u, 14u}, std::pair{19u, 13u}, std::pair{7u, 1u}, std::pair{3u, 5u}})
      run_partition(2, hw.first, hw.second, C, 7, seed += 2);
  run_partition(1, 33, 30, 16, 14, 50);  // TinyViT's 64 → 70 padding at a small size
  run_partition(1, 4, 4, 4, 1, 51);
}

TEST(KernelWindow, ReverseCropsAndAddsResidual) {
  uint32_t seed = 100;
  for (int residual : {0, 1, 2})
    for (uint32_t C : {8u, 7u})
      for (auto hw : {std::pair{14u, 14u}, std::pair{19u, 13u}, std::pair{5u, 9u}})
        run_reverse(2, hw.first, hw.second, C, 7, residual, seed += 2);
  run_reverse(1, 33, 30, 16, 14, 1, 150);
}

TEST(KernelWindow, RoundTripIsIdentity) {
  const uint32_t B = 2, H = 10, W = 11, C = 4, win = 4;
  auto x = test::random_floats(size_t(B) * H * W * C, 200);
  auto X = test::upload(DType::f32, {B, H, W, C}, x);
  auto Wn = test::arena().tensor(DType::f32, {windows_of(B, H, W, win), win * win, C});
  auto Y = test::arena().tensor(DType::f32, {B, H, W, C});
  gpu::Recorder rec(test::ctx());
  ops::window_partition(rec, X, win, Wn);
  ops::window_reverse(rec, Wn, win, nullptr, Y);
  rec.run();
  test::expect_equal(test::download<float>(Y), x, "round trip");
}

TEST(KernelWindow, EmptyAndErrors) {
  run_partition(0, 7, 7, 4, 7, 300);
  run_reverse(1, 7, 7, 0, 7, 1, 301);
  auto X = test::arena().tensor(DType::f32, {1, 9, 9, 4});
  auto Wn = test::arena().tensor(DType::f32, {4, 49, 4});
  auto Wbad = test::arena().tensor(DType::f32, {1, 49, 4});
  auto Rbad = test::arena().tensor(DType::f32, {1, 9, 8, 4});
  auto X3 = test::arena().tensor(DType::f32, {9, 9, 4});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::window_partition(rec, X, 7, Wbad); }, "out must be f32[4, 49, 4]");
  test::expect_error([&] { ops::window_partition(rec, X3, 7, Wn); }, "x must be f32 [B, H, W, C]");
  test::expect_error([&] { ops::window_partition(rec, X, 0, Wn); }, "win must be >= 1");
  test::expect_error([&] { ops::window_reverse(rec, Wbad, 7, nullptr, X); }, "windows must be f32[4, 49, 4]");
  test::expect_error([&] { ops::window_reverse(rec, Wn, 7, &Rbad, X); }, "residual must be f32 with the shape of out");
}
