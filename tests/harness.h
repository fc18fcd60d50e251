#pragma once
// Shared test harness: one Vulkan context for the whole run (validation on when ESAM_VALIDATION=1, which
// ctest sets), random inputs, upload/download helpers and the fp32 comparison of DEVELOPERS.md.
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "esam/gpu/context.h"
#include "esam/gpu/recorder.h"

namespace esam::test {

gpu::Context& ctx();

// Fresh tensors in a per-test arena (reset between tests).
gpu::Arena& arena();

template <class T>
gpu::Tensor upload(gpu::DType dt, gpu::Shape shape, const std::vector<T>& data) {
  gpu::Tensor t = arena().tensor(dt, std::move(shape));
  EXPECT_EQ(size_t(t.numel()), data.size());
  ctx().upload(t, data.data(), data.size() * sizeof(T));
  return t;
}

template <class T>
std::vector<T> download(const gpu::Tensor& t) {
  std::vector<T> v(t.bytes() / sizeof(T));
  ctx().download(t, v.data(), v.size() * sizeof(T));
  return v;
}

std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f);
std::vector<uint32_t> random_uints(size_t n, uint32_t seed, uint32_t lo, uint32_t hi);  // inclusive

// Normalised error ||got - want|| / max(||want||, tiny); fp32 kernels must stay ≤ 1e-6.
double normalised_error(const std::vector<float>& got, const std::vector<double>& want);
double normalised_error(const std::vector<float>& got, const std::vector<float>& want);

// Asserts the normalised error and that nothing is NaN unless the reference is NaN at the same place.
void expect_close(const std::vector<float>& got, const std::vector<double>& want, double tol = 1e-6,
                  const std::string& what = "");

// Sizes that exercise edge cases: 0, 1, primes, and non-multiples of every tile size.
extern const std::vector<uint32_t> kOddSizes;

}  // namespace esam::test
