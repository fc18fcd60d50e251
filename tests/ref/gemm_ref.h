#pragma once
// Naive CPU reference for the GEMM kernel (double accumulation).
#include <cstdint>
#include <vector>

namespace esam::ref {

// C[b][m][n] = epi(sum_k A[a_off + b*sa + m*lda + k] * B[b_off + b*sb + n*ldb + k] + bias[n]); epi: 0 none, 1 relu, 2
// gelu.
std::vector<double> gemm(const std::vector<float>& A, const std::vector<float>& B, const std::vector<float>* bias,
                         uint32_t M, uint32_t N, uint32_t K, uint32_t epi, uint32_t batch = 1, uint32_t lda = 0,
                         uint32_t ldb = 0, uint64_t sa = 0, uint64_t sb = 0);

double gelu(double x);

}  // namespace esam::ref
