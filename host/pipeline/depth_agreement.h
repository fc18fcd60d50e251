#pragma once
// The one rule for "these two neighbouring depths lie on one surface", shared by the built-in segmenter's
// depth split and SAM's depth-edge cut: |a − b| ≤ max(jump_abs, jump_rel · min(a, b)), all in one unit.
#include <algorithm>
#include <cmath>

namespace esam::pipeline {

inline bool depths_agree(double a, double b, double jump_abs, double jump_rel) {
  return std::abs(a - b) <= std::max(jump_abs, jump_rel * std::min(a, b));
}

}  // namespace esam::pipeline
