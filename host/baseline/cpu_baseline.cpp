#include "baseline/cpu_baseline.h"

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <random>
#include <vector>

namespace esam::baseline {

using Clock = std::chrono::steady_clock;
using RowMat = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

static double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double eigen_gemm_seconds(uint32_t M, uint32_t N, uint32_t K, int threads, int reps) {
  Eigen::setNbThreads(threads);
  RowMat A = RowMat::Random(M, K), B = RowMat::Random(N, K), C(M, N);
  double best = 1e30;
  for (int r = 0; r < reps + 1; ++r) {  // the first run warms caches and the thread pool
    auto t0 = Clock::now();
    C.noalias() = A * B.transpose();
    double s = seconds_since(t0);
    if (r > 0) best = std::min(best, s);
  }
  volatile float sink = C(0, 0);
  (void)sink;
  return best;
}

double memcpy_gbps(size_t bytes, int reps) {
  std::vector<char> a(bytes, 1), b(bytes, 2);
  double best = 1e30;
  for (int r = 0; r < reps + 1; ++r) {
    auto t0 = Clock::now();
    std::memcpy(b.data(), a.data(), bytes);
    double s = seconds_since(t0);
    if (r > 0) best = std::min(best, s);
  }
  volatile char sink = b[bytes / 2];
  (void)sink;
  return 2.0 * double(bytes) / best * 1e-9;
}

double stable_sort_seconds(size_t n, int reps) {
  std::mt19937 rng(1);
  std::vector<std::pair<uint32_t, uint32_t>> base(n);
  for (size_t i = 0; i < n; ++i) base[i] = {uint32_t(rng()), uint32_t(i)};
  double best = 1e30;
  for (int r = 0; r < reps; ++r) {
    auto v = base;
    auto t0 = Clock::now();
    std::stable_sort(v.begin(), v.end(), [](auto& x, auto& y) { return x.first < y.first; });
    best = std::min(best, seconds_since(t0));
  }
  return best;
}

const char* eigen_simd() { return Eigen::SimdInstructionSetsInUse(); }

}  // namespace esam::baseline
