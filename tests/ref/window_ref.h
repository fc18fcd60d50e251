#pragma once
// Naive CPU references of window partition / reverse (zero padding at the bottom and right) and of
// add_broadcast.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esam::ref {

// x [B, H, W, C] -> [B·nh·nw, win·win, C].
std::vector<float> window_partition(const std::vector<float>& x, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                    uint32_t win);

// windows [B·nh·nw, win·win, C] -> [B, H, W, C] (+ residual when given).
std::vector<float> window_reverse(const std::vector<float>& windows, uint32_t B, uint32_t H, uint32_t W, uint32_t C,
                                  uint32_t win, const std::vector<float>* residual);

// out[i] = a[i] + b[i mod b.size()].
std::vector<float> add_broadcast(const std::vector<float>& a, const std::vector<float>& b);

}  // namespace esam::ref
