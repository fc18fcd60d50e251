#pragma once
// Exact rectangular linear assignment (the role of SciPy's linear_sum_assignment in ESAM's online
// merging, docs/inference.md §7.4): shortest augmenting paths with dual potentials (Hungarian / Jonker–Volgenant
// family), O(min(r,c)² · max(r,c)).
#include <cstdint>
#include <vector>

namespace esam::merge {

// Minimises Σ cost[i][assigned(i)] over assignments that use every row when rows ≤ cols, or every
// column when rows > cols (each row and column at most once). cost is row-major rows×cols, finite.
// Returns, for each row, its column or -1. Ties are broken deterministically (the same input always
// gives the same assignment).
std::vector<int32_t> min_cost_assignment(const std::vector<double>& cost, uint32_t rows, uint32_t cols);

// The same maximising Σ weight (ESAM: the similarity matrix).
std::vector<int32_t> max_weight_assignment(const std::vector<double>& weight, uint32_t rows, uint32_t cols);

}  // namespace esam::merge
