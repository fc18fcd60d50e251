#pragma once
// Exclusive prefix sums and stream compaction over u32 arrays (reduce-then-scan: block sums, a
// recursive scan of the block sums, then a downsweep that adds each block's offset). Deterministic;
// integer results are exact (sums wrap modulo 2^32).
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::ops {

// Block shape of the scan kernels. 0 keeps the default; tests use small blocks to exercise several
// recursion levels on modest inputs.
struct ScanTuning {
  uint32_t workgroup = 0;  // invocations per workgroup (power of two, 2..1024; default 16)
  uint32_t items = 0;      // elements per invocation (multiple of 4, 4..64; default 64)
};

// out[i] = in[0] + ... + in[i-1] (out[0] = 0) for the n = in.numel() elements of `in`; `total`, when
// given, is a 1-element u32 tensor that receives the sum of all of them (0 for n = 0).
// in and out: u32 tensors of the same numel (any shape); they must not overlap.
void exclusive_scan_u32(gpu::Recorder& rec, const gpu::Tensor& in, const gpu::Tensor& out, const gpu::Tensor* total,
                        const ScanTuning& tuning = {});

// Stream compaction: writes the indices i with flags[i] != 0 to indices_out[0..count) in ascending
// order and count into count_out[0]. flags: u32 or i32 [n]; indices_out: u32 with at least n elements
// (entries from count on are left untouched); count_out: 1-element u32. No two of them may overlap.
void compact(gpu::Recorder& rec, const gpu::Tensor& flags, const gpu::Tensor& indices_out, const gpu::Tensor& count_out,
             const ScanTuning& tuning = {});

}  // namespace esam::ops
