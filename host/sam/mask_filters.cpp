#include "sam/mask_filters.h"

#include <algorithm>
#include <numeric>

#include <opencv2/core.hpp>

#include "esam/error.h"

namespace esam::sam {

int count_above(const float* logits, int stride, int rows, int cols, float threshold) {
  int n = 0;
  for (int r = 0; r < rows; ++r) {
    const float* row = logits + size_t(r) * stride;
    for (int c = 0; c < cols; ++c) n += row[c] > threshold;
  }
  return n;
}

float stability_score(const float* logits, int stride, int rows, int cols, float threshold, float offset) {
  const int inter = count_above(logits, stride, rows, cols, threshold + offset);
  const int uni = count_above(logits, stride, rows, cols, threshold - offset);
  return uni > 0 ? float(inter) / float(uni) : 0.f;
}

Box mask_box(const cv::Mat& mask) {
  require(mask.type() == CV_8UC1, "sam::mask_box", "expects a CV_8UC1 mask");
  int x0 = mask.cols, y0 = mask.rows, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.rows; ++y) {
    const uint8_t* row = mask.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x)
      if (row[x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = y;
  }
  if (x1 < 0) return {};
  return {x0, y0, x1, y1};
}

double box_iou(const Box& a, const Box& b) {
  const double area_a = double(a.x1 - a.x0) * (a.y1 - a.y0), area_b = double(b.x1 - b.x0) * (b.y1 - b.y0);
  const double w = std::max(0, std::min(a.x1, b.x1) - std::max(a.x0, b.x0));
  const double h = std::max(0, std::min(a.y1, b.y1) - std::max(a.y0, b.y0));
  const double inter = w * h, uni = area_a + area_b - inter;
  return uni > 0 ? inter / uni : 0.0;
}

std::vector<int> box_nms(const std::vector<Box>& boxes, const std::vector<float>& scores, double iou_threshold) {
  require(boxes.size() == scores.size(), "sam::box_nms", "boxes and scores differ in length");
  std::vector<int> order(boxes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return scores[a] > scores[b]; });
  std::vector<int> kept;
  for (int i : order) {
    bool keep = true;
    for (int k : kept)
      if (box_iou(boxes[i], boxes[k]) > iou_threshold) {
        keep = false;
        break;
      }
    if (keep) kept.push_back(i);
  }
  return kept;
}

std::vector<int> containment_nms(const std::vector<cv::Mat>& masks, const std::vector<int>& order, double iou_threshold,
                                 double contain_threshold) {
  std::vector<int> areas(masks.size());
  std::vector<Box> boxes(masks.size());
  for (size_t i = 0; i < masks.size(); ++i) areas[i] = cv::countNonZero(masks[i]), boxes[i] = mask_box(masks[i]);
  std::vector<int> kept;
  for (int i : order) {
    require(i >= 0 && size_t(i) < masks.size(), "sam::containment_nms", "order index out of range");
    if (areas[i] == 0) continue;
    bool keep = true;
    for (int k : kept) {
      // Pixels can only be shared inside both boxes.
      const Box &a = boxes[i], &b = boxes[k];
      const int x0 = std::max(a.x0, b.x0), y0 = std::max(a.y0, b.y0), x1 = std::min(a.x1, b.x1),
                y1 = std::min(a.y1, b.y1);
      if (x0 > x1 || y0 > y1) continue;
      const cv::Rect roi(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
      const int inter = cv::countNonZero(masks[i](roi) & masks[k](roi));
      if (inter == 0) continue;
      const double iou = double(inter) / (areas[i] + areas[k] - inter);
      const bool part = areas[k] >= areas[i] && double(inter) / areas[i] >= contain_threshold;
      if (part || iou > iou_threshold) {
        keep = false;
        break;
      }
    }
    if (keep) kept.push_back(i);
  }
  return kept;
}

}  // namespace esam::sam
