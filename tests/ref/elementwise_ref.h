#pragma once
// Naive CPU references for the elementwise kernels, in double from the definitions.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

// op codes as ops::Unary: 0 relu, 1 gelu (erf), 2 sigmoid, 3 exp.
std::vector<double> unary(uint32_t op, const std::vector<float>& x);
// op codes as ops::Binary: 0 add, 1 mul.
std::vector<double> binary(uint32_t op, const std::vector<float>& a, const std::vector<float>& b);
// y[i] = x[i] * scale[i % C] + shift[i % C]; a null scale is 1, a null shift is 0.
std::vector<double> channel_affine(const std::vector<float>& x, size_t C, const std::vector<float>* scale,
                                   const std::vector<float>* shift);

}  // namespace esam::ref
