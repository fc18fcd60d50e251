#pragma once
// Deterministic segment reductions without float atomics: row indices are stably sorted by segment id
// (ops::argsort_u32), and one output-stationary kernel reduces every segment's rows in ascending row
// order. The same inputs give bit-identical outputs on every run.
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::ops {

enum class SegmentOp : uint32_t { sum = 0, mean = 1, max = 2 };

// out[s, c] = op over the rows i with segment_ids[i] == s of values[i, c].
//   values: f32 [N, C] (or [N], then C = 1); segment_ids: i32 or u32 with N elements;
//   out: f32 [S, C] (or [S] when values is 1-D).
// Empty segments give 0 for every op. Rows whose id is outside [0, S) (negative i32 ids included) are
// skipped: they write nowhere. Sums (and means) are Kahan-compensated fp32 sums in ascending row order;
// max follows the device's max() for NaN inputs (not specified). N·C must stay below 2^32.
// Known limit on CPU drivers: one invocation reduces a whole segment, and an invocation's loops end after
// DeviceCaps::max_loop_iterations, so a single segment must have fewer rows than that there (ESAM's
// segments — points of a voxel or of a superpoint of one 20,000-point frame — are far below it). Longer
// segments need a split reduction (not built yet).
void segment_reduce(gpu::Recorder& rec, const gpu::Tensor& values, const gpu::Tensor& segment_ids,
                    const gpu::Tensor& out, SegmentOp op);

}  // namespace esam::ops
