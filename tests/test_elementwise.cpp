// Elementwise kernels vs the naive reference: odd sizes on both texel paths, in place, the 2-D grid split.
#include "esam/error.h"
#include "esam/ops/elementwise.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ops/fast_div.h"
#include "ref/elementwise_ref.h"

using namespace esam;
using gpu::DType;

namespace {

const ops::Unary kUnary[] = {ops::Unary::relu, ops::Unary::gelu, ops::Unary::sigmoid, ops::Unary::exp};

// Odd sizes plus multiples of 4 (the RGBA32F path).
std::vector<uint32_t> sizes() {
  auto s = test::kOddSizes;
  for (uint32_t n : {4u, 1028u, 4096u}) s.push_back(n);
  return s;
}

std::string name(const char* op, size_t n) { return std::string(op) + " n=" + std::to_string(n); }

}  // namespace

TEST(KernelElementwise, UnaryOddSizes) {
  uint32_t seed = 10;
  for (auto op : kUnary)
    for (uint32_t n : sizes()) {
      auto x = test::random_floats(n, ++seed, -4.f, 4.f);
      auto X = test::upload(DType::f32, {n}, x);
      auto Y = test::arena().tensor(DType::f32, {n});
      gpu::Recorder rec(test::ctx());
      ops::unary(rec, op, X, Y);
      rec.run();
      test::expect_close(test::download<float>(Y), ref::unary(uint32_t(op), x), 1e-6,
                         name("unary", n) + " op " + std::to_string(int(op)));
    }
}

TEST(KernelElementwise, BinaryOddShapes) {
  uint32_t seed = 100;
  for (auto op : {ops::Binary::add, ops::Binary::mul})
    for (uint32_t n : sizes()) {
      const gpu::Shape shape = n % 2 ? gpu::Shape{n} : gpu::Shape{2, n / 2};
      auto a = test::random_floats(n, ++seed), b = test::random_floats(n, ++seed);
      auto A = test::upload(DType::f32, shape, a), B = test::upload(DType::f32, shape, b);
      auto Y = test::arena().tensor(DType::f32, shape);
      gpu::Recorder rec(test::ctx());
      ops::binary(rec, op, A, B, Y);
      rec.run();
      test::expect_close(test::download<float>(Y), ref::binary(uint32_t(op), a, b), 1e-6, name("binary", n));
    }
}

TEST(KernelElementwise, ChannelAffineOddShapes) {
  uint32_t seed = 200;
  for (uint32_t rows : {0u, 1u, 7u, 61u})
    for (uint32_t C : {1u, 3u, 4u, 13u, 64u, 67u, 257u})
      for (int variant = 0; variant < 4; ++variant) {
        const bool with_scale = variant != 1, with_shift = variant != 2;
        auto x = test::random_floats(size_t(rows) * C, ++seed);
        auto scale = test::random_floats(C, ++seed, 0.5f, 2.f), shift = test::random_floats(C, ++seed);
        auto X = test::upload(DType::f32, {rows, C}, x);
        auto S = test::upload(DType::f32, {C}, scale), H = test::upload(DType::f32, {C}, shift);
        auto Y = test::arena().tensor(DType::f32, {rows, C});
        gpu::Recorder rec(test::ctx());
        ops::channel_affine(rec, X, with_scale ? &S : nullptr, with_shift ? &H : nullptr, Y);
        rec.run();
        auto want = ref::channel_affine(x, C, with_scale ? &scale : nullptr, with_shift ? &shift : nullptr);
        test::expect_close(
            test::download<float>(Y), want, 1e-6,
            "rows=" + std::to_string(rows) + " C=" + std::to_string(C) + " variant " + std::to_string(variant));
      }
}

TEST(KernelElementwise, InPlace) {
  for (uint32_t n : {1031u, 1032u}) {
    auto x = test::random_floats(n, 300 + n), y = test::random_floats(n, 400 + n);
    auto scale = test::random_floats(n % 2 ? 1031 : 8, 5), shift = test::random_floats(scale.size(), 6);
    const uint32_t C = uint32_t(scale.size());
    auto X = test::upload(DType::f32, {n / C, C}, x), Y = test::upload(DType::f32, {n / C, C}, y);
    auto S = test::upload(DType::f32, {C}, scale), H = test::upload(DType::f32, {C}, shift);
    gpu::Recorder rec(test::ctx());
    ops::unary(rec, ops::Unary::gelu, X, X);      // X = gelu(x)
    ops::binary(rec, ops::Binary::add, X, Y, Y);  // Y = gelu(x) + y
    ops::binary(rec, ops::Binary::mul, Y, X, Y);  // Y = (gelu(x) + y) * gelu(x)
    ops::channel_affine(rec, Y, &S, &H, Y);       // Y = Y * scale + shift
    rec.run();
    std::vector<float> g(n), want(n);
    for (size_t i = 0; i < n; ++i) {
      g[i] = float(ref::unary(1, {x[i]})[0]);
      want[i] = (g[i] + y[i]) * g[i] * scale[i % C] + shift[i % C];
    }
    test::expect_close(test::download<float>(X), std::vector<double>(g.begin(), g.end()), 1e-6, "gelu in place");
    test::expect_close(test::download<float>(Y), std::vector<double>(want.begin(), want.end()), 1e-6, "chain in place");
  }
}

TEST(KernelElementwise, GridSplitBeyond65535Groups) {
  const uint32_t n = 65535u * 256u + 1029u;  // > 65535 groups of 64 invocations x 4 elements
  auto x = test::random_floats(n, 7);
  auto X = test::upload(DType::f32, {n}, x);
  auto Y = test::arena().tensor(DType::f32, {n});
  gpu::Recorder rec(test::ctx());
  ops::unary(rec, ops::Unary::relu, X, Y);
  rec.run();
  std::vector<float> want(n);
  for (size_t i = 0; i < n; ++i) want[i] = x[i] > 0 ? x[i] : 0.f;
  test::expect_equal(test::download<float>(Y), want, "relu n=" + std::to_string(n));
}

TEST(KernelElementwise, ShapeErrorsAreClear) {
  auto A = test::arena().tensor(DType::f32, {4, 8});
  auto B = test::arena().tensor(DType::f32, {8, 4});
  auto S = test::arena().tensor(DType::f32, {7});
  auto I = test::arena().tensor(DType::i32, {4, 8});
  gpu::Recorder rec(test::ctx());

  test::expect_error([&] { ops::binary(rec, ops::Binary::add, A, B, A); }, "f32[4, 8] vs f32[8, 4]");
  test::expect_error([&] { ops::unary(rec, ops::Unary::relu, I, A); }, "must be f32");
  test::expect_error([&] { ops::channel_affine(rec, A, &S, nullptr, A); }, "C = 8");
}

TEST(KernelElementwise, FastDivisionIsExact) {
  // The magic-number division of shaders/fast_div.glsl (used for the channel / row index), checked on
  // the host with the same arithmetic for divisors of every size and numerators up to 2^31 - 1.
  std::vector<uint32_t> divisors;
  for (uint32_t d = 1; d <= 2048; ++d) divisors.push_back(d);
  for (uint32_t k = 11; k < 32; ++k)
    for (int64_t delta : {-1, 0, 1}) divisors.push_back(uint32_t((int64_t(1) << k) + delta));
  for (uint32_t d : test::random_uints(2000, 9, 2, 0x7fffffffu)) divisors.push_back(d);
  const auto numerators = test::random_uints(200, 10, 0, 0x7fffffffu);
  size_t bad = 0;
  for (uint32_t d : divisors) {
    const auto f = ops::detail::fast_div(d);
    auto check = [&](uint64_t n) {
      if (n >= (uint64_t(1) << 31)) return;
      if (ops::detail::fast_div_apply(uint32_t(n), f) != uint32_t(n / d) && bad++ < 5)
        ADD_FAILURE() << n << " / " << d << ": got " << ops::detail::fast_div_apply(uint32_t(n), f);
    };
    const uint64_t top = 0x7fffffffu;
    for (uint64_t n : {uint64_t(0), uint64_t(1), uint64_t(d) - 1, uint64_t(d), uint64_t(d) + 1, 2 * uint64_t(d) - 1,
                       top, top / d * d, top / d * d - 1})
      check(n);
    for (uint32_t n : numerators) check(n);
  }
  EXPECT_EQ(bad, 0u);
}
