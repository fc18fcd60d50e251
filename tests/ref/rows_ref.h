#pragma once
// Naive CPU references for the row kernels over [rows, C] (double accumulation, from the definitions).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

// (x − mean) / sqrt(var + eps) · gamma + beta with the biased variance; null gamma = 1, null beta = 0.
std::vector<double> layer_norm(const std::vector<float>& x, size_t rows, size_t C, const std::vector<float>* gamma,
                               const std::vector<float>* beta, double eps);

// Softmax per row; mask (nonzero = −∞ logit) optional; a row without an unmasked finite max gives zeros.
std::vector<double> softmax(const std::vector<float>& x, size_t rows, size_t C, const std::vector<uint8_t>* mask);

std::vector<double> row_sum(const std::vector<float>& x, size_t rows, size_t C);
std::vector<double> row_max(const std::vector<float>& x, size_t rows, size_t C);       // NaN propagates
std::vector<uint32_t> row_argmax(const std::vector<float>& x, size_t rows, size_t C);  // first max; NaN is max

}  // namespace esam::ref
