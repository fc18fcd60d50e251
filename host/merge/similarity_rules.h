#pragma once
// The two ways the online merger scores (stored instance m, new instance k) pairs; the assignment and
// the state update are the same for both.
//   learned   (docs/inference.md §7.4): C = max(F_m · f_k × IoU(B_m, b_k), 0) · [label_m == label_k],
//             computed on the GPU (ops::merge_similarity).
//   geometric (training-free baseline, SAM3D-style hand-crafted merging): with the masks as sets of
//             coarse cells (overlap_cell³ map voxels, 8 cm by default: a frame's 20,000 samples hit only a
//             fraction of the 2 cm voxels of what it sees, so two views of one surface share few voxels
//             but nearly all cells), o = |C_m ∩ C_k| / min(|C_m|, |C_k|) (how much of the smaller one the
//             other already covers); C = o × IoU(B_m ⊕ r, b_k ⊕ r) when o ≥ min_overlap, else 0, the
//             boxes grown by r = box_margin on every side (a planar surface's box has no volume, its
//             IoU would be 0 or noise-driven). The overlap
//             decides whether two observations are the same surface; the box IoU prefers, among
//             overlapping candidates, the stored instance of the same extent (a fragment does not swallow
//             a whole object).
#include <array>
#include <cstdint>
#include <vector>

#include "merge/merged_instance.h"

namespace esam::gpu {
class Context;
}

namespace esam::merge {

// Axis-aligned 3-D IoU of two corner boxes, union clamped below at 1e-6 (docs/inference.md §7.4).
double box_iou(const float* a, const float* b);

// |a ∩ b| of two sorted unique lists.
template <class T>
size_t sorted_intersection_size(const std::vector<T>& a, const std::vector<T>& b);

// One new instance of the current frame, already mapped onto the voxel map.
struct FrameObservation {
  std::vector<uint32_t> voxels;  // sorted unique
  std::vector<uint64_t> cells;   // sorted unique coarse cells (geometric rule)
  float score = 0;
  int32_t label = 0;
  std::array<float, 6> box{};
  std::vector<float> feature, query;
};

// K_prev × K_cur similarity, row-major, for the geometric rule (CPU).
std::vector<float> geometric_similarity(const std::vector<MergedInstance>& prev,
                                        const std::vector<FrameObservation>& cur, double min_overlap,
                                        double box_margin);

// K_prev × K_cur similarity for the learned rule on the device (features must all have the same
// length D ≥ 1; label gating when class_aware). Ablations drop one factor of the product: use_box = false
// gives every box the same unit cube (IoU 1), use_feature = false every feature the same unit vector (dot 1).
std::vector<float> learned_similarity(gpu::Context& ctx, const std::vector<MergedInstance>& prev,
                                      const std::vector<FrameObservation>& cur, bool class_aware, bool use_box = true,
                                      bool use_feature = true);

}  // namespace esam::merge
