#pragma once
// Naive CPU reference for the radix sort: std::stable_sort of (key, value) pairs.
#include <cstdint>
#include <vector>

namespace esam::ref {

// Sorts the pairs stably by the low key_bits bits of the key (0..32); keys and values stay paired.
void stable_sort_pairs(std::vector<uint32_t>& keys, std::vector<uint32_t>& values, uint32_t key_bits = 32);

}  // namespace esam::ref
