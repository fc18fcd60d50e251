#include "ref/rows_ref.h"

#include <cmath>
#include <limits>

namespace esam::ref {

std::vector<double> layer_norm(const std::vector<float>& x, size_t rows, size_t C, const std::vector<float>* gamma,
                               const std::vector<float>* beta, double eps) {
  std::vector<double> y(rows * C);
  for (size_t r = 0; r < rows; ++r) {
    const float* row = &x[r * C];
    double mean = 0, var = 0;
    for (size_t c = 0; c < C; ++c) mean += row[c];
    mean /= double(C);
    for (size_t c = 0; c < C; ++c) var += (row[c] - mean) * (row[c] - mean);
    var /= double(C);
    const double rstd = 1.0 / std::sqrt(var + eps);
    for (size_t c = 0; c < C; ++c)
      y[r * C + c] = (row[c] - mean) * rstd * (gamma ? (*gamma)[c] : 1.0) + (beta ? (*beta)[c] : 0.0);
  }
  return y;
}

std::vector<double> softmax(const std::vector<float>& x, size_t rows, size_t C, const std::vector<uint8_t>* mask) {
  std::vector<double> y(rows * C, 0.0);
  for (size_t r = 0; r < rows; ++r) {
    auto live = [&](size_t c) { return !mask || (*mask)[r * C + c] == 0; };
    double m = -std::numeric_limits<double>::infinity();
    for (size_t c = 0; c < C; ++c)
      if (live(c)) m = std::max(m, double(x[r * C + c]));
    if (m == -std::numeric_limits<double>::infinity()) continue;
    double s = 0;
    for (size_t c = 0; c < C; ++c)
      if (live(c)) s += std::exp(x[r * C + c] - m);
    for (size_t c = 0; c < C; ++c)
      if (live(c)) y[r * C + c] = std::exp(x[r * C + c] - m) / s;
  }
  return y;
}

std::vector<double> row_sum(const std::vector<float>& x, size_t rows, size_t C) {
  std::vector<double> y(rows, 0.0);
  for (size_t r = 0; r < rows; ++r)
    for (size_t c = 0; c < C; ++c) y[r] += x[r * C + c];
  return y;
}

std::vector<double> row_max(const std::vector<float>& x, size_t rows, size_t C) {
  std::vector<double> y(rows, -std::numeric_limits<double>::infinity());
  for (size_t r = 0; r < rows; ++r)
    for (size_t c = 0; c < C; ++c) {
      const double v = x[r * C + c];
      if (std::isnan(v) || v > y[r]) y[r] = v;
      if (std::isnan(v)) break;
    }
  return y;
}

std::vector<uint32_t> row_argmax(const std::vector<float>& x, size_t rows, size_t C) {
  std::vector<uint32_t> y(rows, 0);
  for (size_t r = 0; r < rows; ++r) {
    double best = -std::numeric_limits<double>::infinity();
    for (size_t c = 0; c < C; ++c) {
      const double v = x[r * C + c];
      if (std::isnan(v)) {
        y[r] = uint32_t(c);
        break;
      }
      if (v > best || c == 0) best = v, y[r] = uint32_t(c);
    }
  }
  return y;
}

}  // namespace esam::ref
