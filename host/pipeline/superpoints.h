#pragma once
// Superpoints of one frame (docs/inference.md §2.1): 2D masks painted into a per-pixel group id image
// (largest mask first, so a pixel takes the id of the smallest mask containing it), each sampled point
// takes its pixel's group, points in no mask are clustered by k-means on (x, y, z, r, g, b), and the ids
// are compacted to 0..M−1 in order (mask superpoints first, in descending mask area, k-means ones last).
#include <cstdint>
#include <vector>

#include "io/rgbd.h"
#include "pipeline/mask_source.h"

namespace esam::pipeline {

struct SuperpointOptions {
  int kmeans_clusters = 20;      // 20 for ESAM-E (FastSAM masks), 8 for ESAM (SAM masks)
  bool small_count_rule = true;  // ESAM-E: fewer than kmeans_clusters unmasked points → one single id
  int kmeans_attempts = 10;      // scikit-learn's n_init
  uint64_t seed = 0;             // cv::theRNG().state before k-means
};

// ESAM (SAM) settings: 8 clusters, no small-count rule.
inline SuperpointOptions esam_sam_superpoints() { return {8, false, 10, 0}; }

// H×W group ids (row-major): −1 where no mask, else the rank of the covering mask in descending-area
// order (ties keep the input order), the smallest covering mask winning. Throws esam::Error on a mask
// whose size or type differs from the set's.
std::vector<int32_t> paint_masks(const MaskSet& masks);

// Order-preserving compaction: each id becomes its rank among the sorted distinct ids. Returns M.
int32_t compact_ids(const std::vector<int64_t>& ids, std::vector<int32_t>& out);

// k-means of the n points (xyz metres and rgb 0–255, unnormalised, as ESAM clusters them) with
// cv::kmeans, k-means++ init, `attempts` restarts (the most compact kept), cv::theRNG().state = seed, and
// scikit-learn's stopping rule (centre shift² ≤ 1e-4 · mean feature variance, ≤ 300 iterations). The
// result does not depend on OpenCV's thread count. Returns a cluster id in
// [0, k) per point; k is clamped to n (ESAM's SAM variant would fail with fewer points than clusters).
std::vector<int32_t> kmeans_labels(const std::vector<float>& xyz, const std::vector<float>& rgb, int k, int attempts,
                                   uint64_t seed);

// Superpoints of the sampled points: `groups` holds a group id per point (−1 = unmasked); unmasked points
// get k-means clusters numbered after the largest group id (or one single id under the small-count rule),
// then everything is compacted. Returns M and fills `superpoints` (N ids in 0..M−1).
int32_t superpoints_from_groups(const std::vector<int32_t>& groups, const io::PointCloud& points,
                                const SuperpointOptions& options, std::vector<int32_t>& superpoints);

// The whole recipe for points that carry pixel indices (io::backproject + sampling): paint, look up each
// point's pixel, superpoints_from_groups. Throws when a point has no pixel index or it lies outside.
int32_t frame_superpoints(const MaskSet& masks, const io::PointCloud& points, const SuperpointOptions& options,
                          std::vector<int32_t>& superpoints);

}  // namespace esam::pipeline
