#include "ref/gemm_ref.h"

#include <algorithm>
#include <cmath>

namespace esam::ref {

double gelu(double x) { return 0.5 * x * (1.0 + std::erf(x / std::sqrt(2.0))); }

std::vector<double> gemm(const std::vector<float>& A, const std::vector<float>& B, const std::vector<float>* bias,
                         uint32_t M, uint32_t N, uint32_t K, uint32_t epi, uint32_t batch, uint32_t lda, uint32_t ldb,
                         uint64_t sa, uint64_t sb) {
  if (!lda) lda = K;
  if (!ldb) ldb = K;
  std::vector<double> C(size_t(batch) * M * N);
  for (uint32_t b = 0; b < batch; ++b)
    for (uint32_t m = 0; m < M; ++m)
      for (uint32_t n = 0; n < N; ++n) {
        double s = bias ? (*bias)[n] : 0.0;
        for (uint32_t k = 0; k < K; ++k) s += double(A[b * sa + size_t(m) * lda + k]) * B[b * sb + size_t(n) * ldb + k];
        if (epi == 1) s = std::max(s, 0.0);
        if (epi == 2) s = gelu(s);
        C[(size_t(b) * M + m) * N + n] = s;
      }
  return C;
}

}  // namespace esam::ref
