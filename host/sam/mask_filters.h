#pragma once
// The scores and suppression steps of SAM's automatic mask generator: stability score, mask boxes, box
// NMS (torchvision's rule) and the containment-aware NMS of the `whole` policy. All deterministic: ties
// keep the candidates' given order.
#include <vector>

#include <opencv2/core.hpp>

namespace esam::sam {

// Inclusive pixel bounds of a mask, as segment_anything's batched_mask_to_box: x1, y1 are the last
// column / row inside (a one-pixel mask has x0 == x1); an empty mask gives all zeros.
struct Box {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool operator==(const Box&) const = default;
};

// Stability score of one logit image restricted to its top-left valid_rows × valid_cols (the un-padded
// part): |logit > threshold + offset| / |logit > threshold − offset|; 0 when the denominator is 0
// (SAM divides and gets NaN, which fails every threshold). `stride` = floats per row.
float stability_score(const float* logits, int stride, int valid_rows, int valid_cols, float threshold, float offset);
// Pixels with logit > threshold in the same region.
int count_above(const float* logits, int stride, int valid_rows, int valid_cols, float threshold);

Box mask_box(const cv::Mat& mask);  // CV_8UC1, non-zero = inside
// torchvision's box_iou on these boxes: areas (x1 − x0)·(y1 − y0), so degenerate boxes have area 0 (IoU 0).
double box_iou(const Box& a, const Box& b);

// Greedy NMS as torchvision.ops.nms: visit by score descending (stable: equal scores keep the given
// order), drop every later box whose IoU with a kept one is > iou_threshold. Returns the kept indices in
// visiting order.
std::vector<int> box_nms(const std::vector<Box>& boxes, const std::vector<float>& scores, double iou_threshold);

// Containment-aware NMS over full-resolution masks, visited in the given order (callers sort larger
// first): a mask is dropped when intersection / its own area ≥ contain_threshold with a kept mask of at
// least its area (it is a part of a kept whole), or when the mask IoU with a kept one is > iou_threshold.
// Empty masks are dropped. Returns the kept indices in visiting order.
std::vector<int> containment_nms(const std::vector<cv::Mat>& masks, const std::vector<int>& order, double iou_threshold,
                                 double contain_threshold);

}  // namespace esam::sam
