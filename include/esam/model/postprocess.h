#pragma once
// Per-frame post-processing (docs/inference.md §6): top-k candidates, mask-quality rescoring, matrix NMS (linear
// kernel, soft masks), mask and score thresholds, box corners, and the merge head on the kept object queries.
// The Q×N work (sigmoid, statistics, soft intersections) runs on the device, the K×K parts on the host.
#include <cstdint>
#include <vector>

#include "esam/gpu/recorder.h"
#include "esam/model/config.h"
#include "esam/model/frame_io.h"
#include "esam/model/pooling.h"
#include "esam/model/query_decoder.h"
#include "esam/model/weights.h"

namespace esam::model {

// Matrix NMS with the linear kernel as mmdet's mask_matrix_nms computes it, given the candidates'
// scores, labels, soft areas and soft intersections (K×K, row-major). Candidates are first sorted by
// descending score (stable: ties keep the lower index first); with a < b in that order,
//   iou_ab = I_ab / (A_a + A_b − I_ab) for equal labels (0 otherwise), comp_a = max_{h<a} iou_ha,
//   decay_b = min over all a of (1 − iou_ab) / (1 − comp_a)   (iou_ab = 0 for a ≥ b),
// and the decayed scores are sorted again (stable). A term with comp_a = 1 (a duplicate mask, where the
// reference divides by zero) is skipped. Returns the candidate indices in output order and their scores.
struct NmsResult {
  std::vector<int32_t> order;
  std::vector<float> scores;
};
NmsResult matrix_nms_linear(const std::vector<float>& scores, const std::vector<int32_t>& labels,
                            const std::vector<float>& areas, const std::vector<float>& inter);

// Runs the post-processing of one frame: records the device part on `rec`, submits and waits, then
// finishes on the host. Uses cfg.topk_insts, sp_score_thr, inst_score_thr, npoint_thr and the merge head
// when cfg.merge_head (else merge_dim = 0). Instances come in descending score order; box corners need the
// box head (else all zero). `dec` and `pool` must stay valid until the call returns.
FrameInstances postprocess(gpu::Recorder& rec, const Weights& weights, const ModelConfig& cfg, const DecoderResult& dec,
                           const PoolingResult& pool);

}  // namespace esam::model
