#pragma once
// The similarity matrix of ESAM's online merging (docs/inference.md §7.4), computed on the device.
#include "esam/gpu/recorder.h"

namespace esam::ops {

// out[m][k] = max(prev_feats[m] · cur_feats[k] × IoU(prev_boxes[m], cur_boxes[k]), 0), times
// [prev_labels[m] == cur_labels[k]] when labels are given (class-aware models).
// feats: f32 [M, D] and [K, D]; boxes: f32 [M, 6] and [K, 6] as corners (x1, y1, z1, x2, y2, z2);
// labels: i32 [M] and [K] (both or neither); out: f32 [M, K].
void merge_similarity(gpu::Recorder& rec, const gpu::Tensor& prev_feats, const gpu::Tensor& cur_feats,
                      const gpu::Tensor& prev_boxes, const gpu::Tensor& cur_boxes, const gpu::Tensor* prev_labels,
                      const gpu::Tensor* cur_labels, const gpu::Tensor& out);

}  // namespace esam::ops
