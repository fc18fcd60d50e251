#pragma once
// The two ways the online merger scores (stored instance m, new instance k) pairs; the assignment and
// the state update are the same for both.
//   learned   (spec §7.4 steps 2–4): C = max(F_m · f_k × IoU(B_m, b_k), 0) · [label_m == label_k],
//             computed on the GPU (ops::merge_similarity).
//   geometric (training-free baseline, SAM3D-style hand-crafted merging): with the masks as sets of map
//             voxels, o = |V_m ∩ V_k| / min(|V_m|, |V_k|) (how much of the smaller one the other already
//             covers); C = o × IoU(B_m, b_k) when o ≥ min_overlap, else 0. The overlap decides whether
//             two observations are the same surface; the box IoU prefers, among overlapping candidates,
//             the stored instance of the same extent (a fragment does not swallow a whole object).
#include <array>
#include <cstdint>
#include <vector>

#include "merge/merged_instance.h"

namespace esam::gpu {
class Context;
}

namespace esam::merge {

// Axis-aligned 3-D IoU of two corner boxes, union clamped below at 1e-6 (spec §7.4 step 3).
double box_iou(const float* a, const float* b);

// |a ∩ b| of two sorted unique index lists.
size_t sorted_intersection_size(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b);

// One new instance of the current frame, already mapped onto the voxel map.
struct FrameObservation {
  std::vector<uint32_t> voxels;  // sorted unique
  float score = 0;
  int32_t label = 0;
  std::array<float, 6> box{};
  std::vector<float> feature, query;
};

// K_prev × K_cur similarity, row-major, for the geometric rule (CPU).
std::vector<float> geometric_similarity(const std::vector<MergedInstance>& prev,
                                        const std::vector<FrameObservation>& cur, double min_overlap);

// K_prev × K_cur similarity for the learned rule on the device (features must all have the same
// length D ≥ 1; label gating when class_aware).
std::vector<float> learned_similarity(gpu::Context& ctx, const std::vector<MergedInstance>& prev,
                                      const std::vector<FrameObservation>& cur, bool class_aware);

}  // namespace esam::merge
