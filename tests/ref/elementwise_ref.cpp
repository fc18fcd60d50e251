#include "ref/elementwise_ref.h"

#include <cmath>

#include "ref/gemm_ref.h"

namespace esam::ref {

std::vector<double> unary(uint32_t op, const std::vector<float>& x) {
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double v = x[i];
    y[i] = op == 0 ? (v > 0 ? v : 0.0) : op == 1 ? gelu(v) : op == 2 ? 1.0 / (1.0 + std::exp(-v)) : std::exp(v);
  }
  return y;
}

std::vector<double> binary(uint32_t op, const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<double> y(a.size());
  for (size_t i = 0; i < a.size(); ++i) y[i] = op == 0 ? double(a[i]) + b[i] : double(a[i]) * b[i];
  return y;
}

std::vector<double> channel_affine(const std::vector<float>& x, size_t C, const std::vector<float>* scale,
                                   const std::vector<float>* shift) {
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const size_t c = i % C;
    y[i] = double(x[i]) * (scale ? (*scale)[c] : 1.0) + (shift ? (*shift)[c] : 0.0);
  }
  return y;
}

}  // namespace esam::ref
