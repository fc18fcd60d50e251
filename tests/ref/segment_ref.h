#pragma once
// Naive CPU reference for segment reductions (double accumulation).
#include <cstdint>
#include <vector>

namespace esam::ref {

// out[s][c] = op over rows i with ids[i] == s of values[i * C + c]; op: 0 sum, 1 mean, 2 max. Rows
// whose id is outside [0, S) are ignored; empty segments give 0.
std::vector<double> segment_reduce(const std::vector<float>& values, const std::vector<int64_t>& ids, uint32_t C,
                                   uint32_t S, uint32_t op);

}  // namespace esam::ref
