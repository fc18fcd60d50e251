#include "sam/prompt_points.h"

#include <algorithm>
#include <string>

#include <opencv2/imgproc.hpp>

#include "esam/error.h"

namespace esam::sam {

std::vector<cv::Point2f> build_point_grid(int n) {
  require(n >= 1, "sam::build_point_grid", "points per side must be ≥ 1, got " + std::to_string(n));
  std::vector<cv::Point2f> pts;
  pts.reserve(size_t(n) * n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) pts.emplace_back(float((i + 0.5) / n), float((j + 0.5) / n));
  return pts;
}

std::vector<cv::Point2f> grid_prompts(int n, int width, int height) {
  auto pts = build_point_grid(n);
  for (auto& p : pts) p.x *= float(width), p.y *= float(height);
  return pts;
}

std::vector<SegmentPrompt> segment_prompts(const pipeline::MaskSet& segments, const SegmentPromptOptions& o) {
  std::vector<SegmentPrompt> out;
  for (size_t s = 0; s < segments.masks.size(); ++s) {
    const cv::Mat& m = segments.masks[s];
    require(m.type() == CV_8UC1, "sam::segment_prompts", "segment " + std::to_string(s) + " is not CV_8UC1");
    const int area = cv::countNonZero(m);
    if (area == 0 || area < o.min_area) continue;
    // A zero border makes the image edge count as outside.
    cv::Mat padded, dist;
    cv::copyMakeBorder(m != 0, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, 0);
    cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    float best = -1;
    cv::Point at;
    for (int y = 0; y < m.rows; ++y) {
      const float* row = dist.ptr<float>(y + 1) + 1;
      for (int x = 0; x < m.cols; ++x)
        if (row[x] > best) best = row[x], at = {x, y};
    }
    out.push_back({cv::Point2f(float(at.x), float(at.y)), int(s), area});
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const SegmentPrompt& a, const SegmentPrompt& b) { return a.area > b.area; });
  if (out.size() > size_t(std::max(0, o.max_prompts))) out.resize(size_t(std::max(0, o.max_prompts)));
  return out;
}

}  // namespace esam::sam
