#pragma once
// Geometric-aware pooling (docs/inference.md §4, `pool.` weights): per-point features → one feature per superpoint,
// plus the superpoint centres and the per-point weights reused by the decoder's layer-2 mask (docs/inference.md §5.4).
// A config with pooling = average gives the plain mean of the point features and unit weights instead.
#include <cstdint>
#include <string>
#include <vector>

#include "esam/gpu/recorder.h"
#include "esam/model/weights.h"

namespace esam::model {

struct PoolingResult {
  gpu::Tensor sp_feats;     // f32 [M, C]: mean over P_s of w_j·F_P[j], plus the global max feature g_s
  gpu::Tensor sp_xyz;       // f32 [M, 3]: mean xyz of each superpoint
  gpu::Tensor weights;      // f32 [N]: w_j = 2·sigmoid(·) in (0, 2)
  gpu::Tensor point_order;  // i32 [N]: point indices sorted (stably) by superpoint
  gpu::Tensor sp_start;     // i32 [M + 1]: superpoint s owns point_order[sp_start[s] .. sp_start[s + 1])
  gpu::Tensor superpoints;  // i32 [N]: the caller's superpoint id of each point (not a copy: the caller's tensor)
};

// point_feats f32 [N, C] (C = config().point_dim()), xyz f32 [N, 3] (metres), superpoints i32 [N] with ids
// 0..M−1 each used at least once (the caller checks contiguity on the host: the ids are uploaded from there).
// Results live in `arena`; intermediates in the recorder's scratch. Records only (no submit).
PoolingResult geo_pool(gpu::Recorder& rec, gpu::Arena& arena, const Weights& weights, const gpu::Tensor& point_feats,
                       const gpu::Tensor& xyz, const gpu::Tensor& superpoints, int32_t num_superpoints);

}  // namespace esam::model

namespace esam::model {
// Host-side check of a frame's superpoint ids before upload: M ≥ 1, every id in [0, M) and every id used
// (contiguous). Throws esam::Error naming `what` and the first offending point or id.
void check_superpoints(const std::vector<int32_t>& ids, int32_t num_superpoints, const std::string& what);
}  // namespace esam::model
