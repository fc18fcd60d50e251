#include "pipeline/superpoints.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/error.h"

namespace esam::pipeline {

std::vector<int32_t> paint_masks(const MaskSet& set) {
  require(set.width > 0 && set.height > 0, "paint_masks", "mask set has no size");
  std::vector<int> area(set.masks.size());
  for (size_t i = 0; i < set.masks.size(); ++i) {
    const cv::Mat& m = set.masks[i];
    require(m.type() == CV_8UC1 && m.cols == set.width && m.rows == set.height, "paint_masks",
            "mask " + std::to_string(i) + " is not an 8-bit " + std::to_string(set.width) + "x" +
                std::to_string(set.height) + " image");
    area[i] = cv::countNonZero(m);
  }
  // Largest first; equal areas keep their order (Python's stable sorted(…, reverse=True)).
  std::vector<size_t> order(set.masks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return area[a] > area[b]; });
  // Painted only inside each mask's bounding box: segmenter masks are small and many.
  std::vector<int32_t> ids(size_t(set.width) * set.height, -1);
  cv::Mat id_image(set.height, set.width, CV_32SC1, ids.data());
  for (size_t rank = 0; rank < order.size(); ++rank) {
    const cv::Mat& m = set.masks[order[rank]];
    if (area[order[rank]] == 0) continue;
    const cv::Rect box = cv::boundingRect(m);
    id_image(box).setTo(cv::Scalar(double(rank)), m(box));
  }
  return ids;
}

int32_t compact_ids(const std::vector<int64_t>& ids, std::vector<int32_t>& out) {
  std::vector<int64_t> distinct(ids);
  std::sort(distinct.begin(), distinct.end());
  distinct.erase(std::unique(distinct.begin(), distinct.end()), distinct.end());
  out.resize(ids.size());
  for (size_t i = 0; i < ids.size(); ++i)
    out[i] = int32_t(std::lower_bound(distinct.begin(), distinct.end(), ids[i]) - distinct.begin());
  return int32_t(distinct.size());
}

std::vector<int32_t> kmeans_labels(const std::vector<float>& xyz, const std::vector<float>& rgb, int k, int attempts,
                                   uint64_t seed) {
  require(xyz.size() == rgb.size() && xyz.size() % 3 == 0, "kmeans_labels", "xyz and rgb must both be N×3");
  require(k > 0 && attempts > 0, "kmeans_labels", "k and attempts must be positive");
  const int n = int(xyz.size() / 3);
  if (n == 0) return {};
  cv::Mat data(n, 6, CV_32F);
  for (int i = 0; i < n; ++i) {
    float* row = data.ptr<float>(i);
    for (int c = 0; c < 3; ++c) row[c] = xyz[size_t(3 * i + c)], row[3 + c] = rgb[size_t(3 * i + c)];
  }
  k = std::min(k, n);
  // scikit-learn's stopping rule: centre shift² ≤ tol · (mean per-feature variance), tol 1e-4, at most
  // 300 iterations. OpenCV compares the largest centre shift with epsilon, so epsilon = √(tol · var).
  double mean_var = 0;
  for (int c = 0; c < 6; ++c) {
    cv::Scalar m, sd;
    cv::meanStdDev(data.col(c), m, sd);
    mean_var += sd[0] * sd[0] / 6.0;
  }
  const double epsilon = std::sqrt(1e-4 * mean_var);
  cv::Mat labels, centers;
  // OpenCV's RNG is a multiply-with-carry generator that stays at 0 from state 0, so 0 is mapped the way
  // cv::RNG(0) maps it. The caller's RNG state is restored afterwards.
  const uint64_t saved = cv::theRNG().state;
  cv::theRNG().state = seed ? seed : 0xffffffffull;
  cv::kmeans(data, k, labels, cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 300, epsilon), attempts,
             cv::KMEANS_PP_CENTERS, centers);
  cv::theRNG().state = saved;
  return std::vector<int32_t>(labels.ptr<int32_t>(), labels.ptr<int32_t>() + n);
}

int32_t superpoints_from_groups(const std::vector<int32_t>& groups, const io::PointCloud& points,
                                const SuperpointOptions& o, std::vector<int32_t>& superpoints) {
  require(groups.size() == points.size(), "superpoints_from_groups",
          std::to_string(groups.size()) + " group ids for " + std::to_string(points.size()) + " points");
  require(o.kmeans_clusters > 0, "superpoints_from_groups", "kmeans_clusters must be positive");
  std::vector<int64_t> ids(groups.begin(), groups.end());
  std::vector<size_t> unmasked;
  int64_t next = 0;  // first id after the largest group id
  for (size_t i = 0; i < groups.size(); ++i) {
    require(groups[i] >= -1, "superpoints_from_groups", "group ids must be ≥ −1");
    if (groups[i] < 0) unmasked.push_back(i);
    next = std::max<int64_t>(next, int64_t(groups[i]) + 1);
  }
  if (!unmasked.empty()) {
    if (o.small_count_rule && unmasked.size() < size_t(o.kmeans_clusters)) {
      for (size_t i : unmasked) ids[i] = next;
    } else {
      const io::PointCloud rest = io::select_points(points, unmasked);
      const auto labels = kmeans_labels(rest.xyz, rest.rgb, o.kmeans_clusters, o.kmeans_attempts, o.seed);
      for (size_t j = 0; j < unmasked.size(); ++j) ids[unmasked[j]] = next + labels[j];
    }
  }
  return compact_ids(ids, superpoints);
}

int32_t frame_superpoints(const MaskSet& masks, const io::PointCloud& points, const SuperpointOptions& o,
                          std::vector<int32_t>& superpoints) {
  require(points.pixel.size() == points.size(), "frame_superpoints", "the points carry no pixel indices");
  const std::vector<int32_t> painted = paint_masks(masks);
  std::vector<int32_t> groups(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const int32_t p = points.pixel[i];
    require(p >= 0 && size_t(p) < painted.size(), "frame_superpoints",
            "pixel index " + std::to_string(p) + " outside the " + std::to_string(masks.width) + "x" +
                std::to_string(masks.height) + " masks");
    groups[i] = painted[size_t(p)];
  }
  return superpoints_from_groups(groups, points, o, superpoints);
}

}  // namespace esam::pipeline
