#include "merge/assignment.h"

#include <cmath>
#include <limits>

#include "esam/error.h"

namespace esam::merge {

namespace {

// Rows ≤ cols: every row gets a column. a(i, j) is 0-based. Classic potentials formulation: each row is
// added by one Dijkstra-like search for the cheapest augmenting path in reduced costs.
std::vector<int32_t> solve_wide(uint32_t n, uint32_t m, const std::vector<double>& a, bool transposed) {
  auto cost = [&](uint32_t i, uint32_t j) { return transposed ? a[size_t(j) * n + i] : a[size_t(i) * m + j]; };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0);
  std::vector<uint32_t> p(m + 1, 0), way(m + 1, 0);  // p[j]: row (1-based) on column j; column 0 is virtual
  for (uint32_t i = 1; i <= n; ++i) {
    p[0] = i;
    uint32_t j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const uint32_t i0 = p[j0];
      double delta = inf;
      uint32_t j1 = 0;
      for (uint32_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = cost(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;  // strict: the lowest column wins ties
      }
      for (uint32_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // augment along the path
      const uint32_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int32_t> row_to_col(n, -1);
  for (uint32_t j = 1; j <= m; ++j)
    if (p[j]) row_to_col[p[j] - 1] = int32_t(j - 1);
  return row_to_col;
}

}  // namespace

std::vector<int32_t> min_cost_assignment(const std::vector<double>& cost, uint32_t rows, uint32_t cols) {
  require(cost.size() == size_t(rows) * cols, "assignment",
          "cost has " + std::to_string(cost.size()) + " entries for a " + std::to_string(rows) + "x" +
              std::to_string(cols) + " matrix");
  for (double c : cost) require(std::isfinite(c), "assignment", "cost matrix has a non-finite entry");
  if (rows == 0 || cols == 0) return std::vector<int32_t>(rows, -1);
  if (rows <= cols) return solve_wide(rows, cols, cost, false);
  // More rows than columns: solve the transpose (every column gets a row) and invert.
  const std::vector<int32_t> col_to_row = solve_wide(cols, rows, cost, true);
  std::vector<int32_t> row_to_col(rows, -1);
  for (uint32_t j = 0; j < cols; ++j) row_to_col[uint32_t(col_to_row[j])] = int32_t(j);
  return row_to_col;
}

std::vector<int32_t> max_weight_assignment(const std::vector<double>& weight, uint32_t rows, uint32_t cols) {
  std::vector<double> neg(weight.size());
  for (size_t i = 0; i < weight.size(); ++i) neg[i] = -weight[i];
  return min_cost_assignment(neg, rows, cols);
}

}  // namespace esam::merge
