#pragma once
// CPU baselines that the benchmark prints beside each GPU figure, measured in the same run.
#include <cstddef>
#include <cstdint>

namespace esam::baseline {

// Best wall time (s) of Eigen's SGEMM C[M,N] = A[M,K] · B[N,K]ᵀ (row-major) over `reps`, with `threads`.
double eigen_gemm_seconds(uint32_t M, uint32_t N, uint32_t K, int threads, int reps);

// Best memcpy bandwidth (GB/s, bytes read + bytes written) over `reps` copies of `bytes`.
double memcpy_gbps(size_t bytes, int reps);

// Best wall time (s) of std::stable_sort of n random (key, value) pairs by key.
double stable_sort_seconds(size_t n, int reps);

const char* eigen_simd();  // instruction sets Eigen was built for, e.g. "AVX512"

}  // namespace esam::baseline
