// The exact assignment solver against brute force on many random small matrices (ties, zero rows,
// rectangular both ways).
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "esam/error.h"
#include "merge/assignment.h"

using esam::merge::max_weight_assignment;
using esam::merge::min_cost_assignment;

namespace {

// Best total cost over every injective map of the smaller side into the larger one.
double brute_force(const std::vector<double>& c, uint32_t r, uint32_t k) {
  const bool wide = r <= k;
  const uint32_t small = wide ? r : k, large = wide ? k : r;
  std::vector<uint32_t> perm(large);
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {  // the first `small` entries of each permutation are the partners of 0..small-1
    double s = 0;
    for (uint32_t i = 0; i < small; ++i) s += wide ? c[size_t(i) * k + perm[i]] : c[size_t(perm[i]) * k + i];
    best = std::min(best, s);
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

double total(const std::vector<double>& c, uint32_t k, const std::vector<int32_t>& a) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (a[i] >= 0) s += c[i * k + size_t(a[i])];
  return s;
}

void check_valid(const std::vector<int32_t>& a, uint32_t r, uint32_t k) {
  ASSERT_EQ(a.size(), r);
  std::vector<int> col_used(k, 0);
  uint32_t assigned = 0;
  for (int32_t j : a) {
    if (j < 0) continue;
    ASSERT_LT(uint32_t(j), k);
    EXPECT_EQ(col_used[size_t(j)]++, 0) << "column used twice";
    assigned++;
  }
  EXPECT_EQ(assigned, std::min(r, k));
}

}  // namespace

TEST(MergeAssignment, MatchesBruteForceOnRandomMatrices) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 600; ++trial) {
    const uint32_t r = 1 + rng() % 6, k = 1 + rng() % 6;
    // Small integer costs make ties common and the optimum exact in double.
    const int range = trial % 3 == 0 ? 2 : 10;
    std::vector<double> c(size_t(r) * k);
    for (auto& x : c) x = double(int(rng() % uint32_t(range)) - range / 2);
    if (trial % 5 == 0) std::fill(c.begin(), c.begin() + k, 0.0);  // an all-zero row
    auto a = min_cost_assignment(c, r, k);
    check_valid(a, r, k);
    EXPECT_DOUBLE_EQ(total(c, k, a), brute_force(c, r, k)) << r << "x" << k << " trial " << trial;
    EXPECT_EQ(a, min_cost_assignment(c, r, k)) << "not deterministic";
  }
}

TEST(MergeAssignment, MaximisesWeightAsEsamMerging) {
  // Two stored instances, three new: the similarity picks (0,2) and (1,0); column 1 stays unmatched.
  const std::vector<double> sim = {0.1, 0.0, 0.9,  //
                                   0.8, 0.2, 0.7};
  auto a = max_weight_assignment(sim, 2, 3);
  EXPECT_EQ(a, (std::vector<int32_t>{2, 0}));
  // All-zero similarity: still a full assignment (the caller keeps only pairs with similarity > 0).
  auto z = max_weight_assignment(std::vector<double>(9, 0.0), 3, 3);
  check_valid(z, 3, 3);
}

TEST(MergeAssignment, EmptyAndBadInput) {
  EXPECT_TRUE(min_cost_assignment({}, 0, 4).empty());
  EXPECT_EQ(min_cost_assignment({}, 3, 0), (std::vector<int32_t>(3, -1)));
  EXPECT_THROW(min_cost_assignment({1.0, 2.0}, 2, 2), esam::Error);
  EXPECT_THROW(min_cost_assignment({1.0, std::nan("")}, 1, 2), esam::Error);
}
