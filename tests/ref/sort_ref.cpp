#include "ref/sort_ref.h"

#include <algorithm>
#include <cstddef>
#include <utility>

namespace esam::ref {

void stable_sort_pairs(std::vector<uint32_t>& keys, std::vector<uint32_t>& values, uint32_t key_bits) {
  const uint32_t mask = key_bits >= 32 ? 0xFFFFFFFFu : (1u << key_bits) - 1u;
  std::vector<std::pair<uint32_t, uint32_t>> pairs(keys.size());
  for (size_t i = 0; i < keys.size(); ++i) pairs[i] = {keys[i], values[i]};
  std::stable_sort(pairs.begin(), pairs.end(),
                   [mask](const auto& a, const auto& b) { return (a.first & mask) < (b.first & mask); });
  for (size_t i = 0; i < keys.size(); ++i) keys[i] = pairs[i].first, values[i] = pairs[i].second;
}

}  // namespace esam::ref
