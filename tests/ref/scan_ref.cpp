#include "ref/scan_ref.h"

#include <cstddef>

namespace esam::ref {

std::vector<uint32_t> exclusive_scan(const std::vector<uint32_t>& in, uint32_t* total) {
  std::vector<uint32_t> out(in.size());
  uint32_t running = 0;
  for (size_t i = 0; i < in.size(); ++i) {
    out[i] = running;
    running += in[i];  // unsigned wrap-around is the defined behaviour
  }
  if (total) *total = running;
  return out;
}

std::vector<uint32_t> compact(const std::vector<uint32_t>& flags) {
  std::vector<uint32_t> kept;
  for (size_t i = 0; i < flags.size(); ++i)
    if (flags[i] != 0) kept.push_back(uint32_t(i));
  return kept;
}

}  // namespace esam::ref
