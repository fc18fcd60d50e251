#pragma once
// Naive CPU references for the row gather/scatter kernels (exact copies, so float results).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

// out[i, :] = src[idx[i], :], zero row where idx[i] is outside [0, rows_src).
std::vector<float> gather_rows(const std::vector<float>& src, size_t rows_src, size_t C,
                               const std::vector<int32_t>& idx);

// out = init; out[idx[i], :] = src[i, :] where idx[i] is inside [0, rows_out) (rows_out = init.size() / C).
std::vector<float> scatter_rows(const std::vector<float>& src, size_t C, const std::vector<int32_t>& idx,
                                std::vector<float> init);

}  // namespace esam::ref
