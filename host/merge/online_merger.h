#pragma once
// ESAM's online merger (docs/inference.md §7.2–7.5, merge_type "count") with masks on the global voxel map:
// per frame, the similarity of every stored instance with every new one (learned or geometric rule,
// similarity_rules.h), an exact maximum-weight assignment, pairs kept when C > 0, running means for
// matched pairs (count incremented first), unmatched new instances registered, nothing ever deleted.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "esam/model/frame_io.h"
#include "merge/merged_instance.h"
#include "merge/similarity_rules.h"

namespace esam::gpu {
class Context;
}

namespace esam::merge {

enum class MergeRule { learned, geometric };

struct MergerOptions {
  MergeRule rule = MergeRule::learned;
  bool class_aware = false;   // label gating (learned rule)
  bool use_box = true;        // learned rule: the box-IoU factor (false: the "no box term" ablation)
  bool use_feature = true;    // learned rule: the contrastive-feature factor (false: "no contrastive term")
  size_t view_cap = 100;      // inscat_topk_insts (200 in the stream config)
  double min_overlap = 0.25;  // geometric rule: cell overlap needed before two masks can merge
  int overlap_cell = 4;       // geometric rule: coarse cell edge in map voxels (4 × 2 cm = 8 cm)
  double box_margin = 0.05;   // geometric rule: metres added to every side of both boxes before the IoU
  // ESAM-VK extension, off (0) by default: the reported score of an instance is its running-mean score
  // times n / (n + score_support), n = the observations merged into it, so that an instance seen once
  // ranks below one confirmed over many frames. ESAM itself reports the running mean (docs/inference.md §7.4).
  double score_support = 0;
  // ESAM-VK extension, off (0) by default: a stored and a new instance merge only when C > merge_threshold.
  // ESAM keeps every assigned pair with C > 0 (docs/inference.md §7.4), so any box overlap with a positive
  // feature dot product merges; entries at or below T are cleared before the assignment, so it pairs
  // the rest as if those were absent.
  double merge_threshold = 0;
  // ESAM-VK extension, off (0) by default: an instance's reported mask keeps a voxel only if at least this
  // fraction of the instance's observations that sampled the voxel had it in their mask. ESAM reports the
  // union of every merged mask (docs/inference.md §7.4), so one frame whose mask bled onto a neighbour adds it
  // for good. Merging itself is unchanged; only the reported masks (OnlineMerger::mask) are voted.
  double mask_vote = 0;
};

struct MergeStats {
  size_t frame_instances = 0, matched = 0, added = 0, total = 0;
};

class OnlineMerger {
 public:
  // ctx is needed by the learned rule only (may be null for the geometric one).
  OnlineMerger(const MergerOptions& options, gpu::Context* ctx);

  // Merges one frame. point_voxels[i] is the map voxel of frame point i (VoxelMap::insert of the same
  // points), instances.masks is K × N over those points. frame is recorded as first/last frame. The
  // geometric rule also needs point_cells[i], the coarse cell key of that voxel
  // (VoxelMap::cell_key(v, overlap_cell)).
  MergeStats merge(const model::FrameInstances& instances, const std::vector<uint32_t>& point_voxels, uint32_t frame,
                   const std::vector<uint64_t>& point_cells = {});
  const MergerOptions& options() const { return options_; }

  // All stored instances, in registration order.
  const std::vector<MergedInstance>& instances() const { return state_; }
  // The returned view (docs/inference.md §7.4): storage order when ≤ view_cap instances, otherwise the
  // view_cap best by reported_score, descending (ties: earlier registration first).
  std::vector<uint32_t> view() const;
  // The score an instance is reported (and ranked) with: its running-mean score, times
  // n / (n + score_support) when score_support > 0 (n = count + 1 observations).
  float reported_score(const MergedInstance& m) const;
  // The mask an instance is reported with: its voxel union (ESAM), or with mask_vote > 0 the voxels with
  // hits ≥ mask_vote · seen. Sorted ascending.
  std::vector<uint32_t> mask(const MergedInstance& m) const;

  size_t frames_merged() const { return frames_; }
  // Bytes held by the state (voxel lists and attribute vectors, by capacity).
  size_t memory_bytes() const;
  void clear();

 private:
  std::vector<FrameObservation> observe(const model::FrameInstances& instances,
                                        const std::vector<uint32_t>& point_voxels,
                                        const std::vector<uint64_t>& point_cells) const;

  MergerOptions options_;
  gpu::Context* ctx_;
  std::vector<MergedInstance> state_;
  size_t frames_ = 0;
};

// The exact running mean of docs/inference.md §7.4 with the already incremented count n:
// X ← (X · n + x) / (n + 1), in float32 as the official tensors are.
inline float running_mean(float X, float x, uint32_t n) { return (X * float(n) + x) / float(n + 1); }

}  // namespace esam::merge
