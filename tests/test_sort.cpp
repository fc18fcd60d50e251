// Radix sort vs std::stable_sort: odd sizes, many equal keys (stability), key_bits < 32, float and
// identity payloads, ~200k elements, empty inputs and argument errors.
#include <cstring>
#include <numeric>

#include "esam/ops/sort.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/sort_ref.h"

using namespace esam;
using gpu::DType;

namespace {

void expect_sorted_like_reference(const std::vector<uint32_t>& keys, const std::vector<uint32_t>& values,
                                  uint32_t key_bits, bool argsort = false, DType value_dtype = DType::u32) {
  const std::string what = "n=" + std::to_string(keys.size()) + " key_bits=" + std::to_string(key_bits);
  const int64_t n = int64_t(keys.size());
  auto k_in = test::upload(DType::u32, {n}, keys);
  auto v_in = test::upload(value_dtype, {n}, values);
  auto k_out = test::arena().tensor(DType::u32, {n});
  auto v_out = test::arena().tensor(value_dtype, {n});
  gpu::Recorder rec(test::ctx());
  if (argsort) {
    ops::argsort_u32(rec, k_in, k_out, v_out, key_bits);
  } else {
    ops::radix_sort_u32(rec, k_in, v_in, k_out, v_out, key_bits);
  }
  rec.run();
  auto want_k = keys, want_v = values;
  ref::stable_sort_pairs(want_k, want_v, key_bits);
  test::expect_equal(test::download<uint32_t>(k_out), want_k, what + " keys");
  test::expect_equal(test::download<uint32_t>(v_out), want_v, what + " values");
}

std::vector<uint32_t> iota(size_t n) {
  std::vector<uint32_t> v(n);
  std::iota(v.begin(), v.end(), 0u);
  return v;
}

}  // namespace

TEST(KernelSort, OddSizesFullKeys) {
  uint32_t seed = 100;
  for (uint32_t n : test::kOddSizes)
    expect_sorted_like_reference(test::random_uints(n, seed, 0, 0xFFFFFFFFu),
                                 test::random_uints(n, seed + 1, 0, 0xFFFFFFFFu), 32),
        seed += 2;
}

TEST(KernelSort, ManyEqualKeysAreStable) {
  // 8 distinct keys over 100k elements, identity payload: any instability reorders the payload.
  expect_sorted_like_reference(test::random_uints(100003, 120, 0, 7), iota(100003), 32);
  // All keys equal; the chunk boundaries (64 keys) must not reorder anything either.
  expect_sorted_like_reference(std::vector<uint32_t>(4099, 5), iota(4099), 32);
}

TEST(KernelSort, KeyBitsBelow32) {
  uint32_t seed = 130;
  for (uint32_t bits : {1u, 3u, 4u, 5u, 13u, 17u, 31u}) {
    const uint32_t hi = (1u << bits) - 1u;
    expect_sorted_like_reference(test::random_uints(30011, seed, 0, hi), iota(30011), bits);
    seed += 1;
  }
  // Bits above key_bits are ignored by the comparison and carried with the key.
  expect_sorted_like_reference(test::random_uints(5003, 140, 0, 0xFFFFFFFFu), iota(5003), 6);
  // key_bits = 0 compares nothing: a stable copy.
  expect_sorted_like_reference(test::random_uints(1031, 141, 0, 0xFFFFFFFFu), iota(1031), 0);
}

TEST(KernelSort, LargeArgsort) {
  const auto keys = test::random_uints(200003, 150, 0, 0xFFFFFFFFu);
  expect_sorted_like_reference(keys, iota(keys.size()), 32, /*argsort=*/true);
  expect_sorted_like_reference(keys, iota(keys.size()), 32, /*argsort=*/false);
}

TEST(KernelSort, FloatPayloadIsMovedBitExact) {
  auto f = test::random_floats(7919, 160, -1e30f, 1e30f);
  std::vector<uint32_t> bits(f.size());
  std::memcpy(bits.data(), f.data(), f.size() * 4);
  expect_sorted_like_reference(test::random_uints(f.size(), 161, 0, 999), bits, 10, false, DType::f32);
}

TEST(KernelSort, EmptyAndSingle) {
  expect_sorted_like_reference({}, {}, 32);
  expect_sorted_like_reference({}, {}, 32, true);
  expect_sorted_like_reference({42u}, {7u}, 32);
  expect_sorted_like_reference({42u}, {0u}, 32, true);
}

TEST(KernelSort, ArgumentErrorsAreClear) {
  auto k = test::arena().tensor(DType::u32, {10});
  auto v = test::arena().tensor(DType::u32, {10});
  auto k2 = test::arena().tensor(DType::u32, {10});
  auto v2 = test::arena().tensor(DType::u32, {10});
  auto small = test::arena().tensor(DType::u32, {9});
  auto f = test::arena().tensor(DType::f32, {10});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::radix_sort_u32(rec, k, v, k2, small); }, "differ in size");
  test::expect_error([&] { ops::radix_sort_u32(rec, f, v, k2, v2); }, "keys must be u32");
  test::expect_error([&] { ops::radix_sort_u32(rec, k, v, k, v2); }, "overlap");
  test::expect_error([&] { ops::radix_sort_u32(rec, k, v, k2, k2); }, "overlap");
  test::expect_error([&] { ops::radix_sort_u32(rec, k, v, k2, v2, 33); }, "key_bits");
  test::expect_error([&] { ops::argsort_u32(rec, k, k2, f); }, "indices_out must be u32");
}
