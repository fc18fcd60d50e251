#pragma once
// Naive CPU references for the scan and stream-compaction kernels.
#include <cstdint>
#include <vector>

namespace esam::ref {

// out[i] = in[0] + ... + in[i-1] modulo 2^32; *total = the sum of all elements.
std::vector<uint32_t> exclusive_scan(const std::vector<uint32_t>& in, uint32_t* total);

// The indices i with flags[i] != 0, ascending.
std::vector<uint32_t> compact(const std::vector<uint32_t>& flags);

}  // namespace esam::ref
