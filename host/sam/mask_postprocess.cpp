#include "sam/mask_postprocess.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "pipeline/depth_agreement.h"

namespace esam::sam {

bool remove_small_regions(cv::Mat& mask, int area_threshold, RegionMode mode) {
  require(mask.type() == CV_8UC1, "sam::remove_small_regions", "expects a CV_8UC1 mask");
  const bool holes = mode == RegionMode::holes;
  const cv::Mat inside = mask != 0;
  cv::Mat working = holes ? (inside == 0) : inside;
  cv::Mat labels, stats, centroids;
  const int n = cv::connectedComponentsWithStats(working, labels, stats, centroids, 8, CV_32S);
  // Label 0 is the part of `working` that is zero (the mask itself for holes, its complement for islands).
  std::vector<uint8_t> fill(size_t(n), 0);
  bool any_small = false;
  for (int l = 1; l < n; ++l)
    if (stats.at<int>(l, cv::CC_STAT_AREA) < area_threshold) fill[l] = 1, any_small = true;
  if (!any_small) {
    mask = inside;
    return false;
  }
  if (holes) {
    fill[0] = 1;  // the mask plus its small holes
  } else {
    int largest = 1;
    bool any_big = false;
    for (int l = 1; l < n; ++l) {
      fill[l] = !fill[l];  // keep the big islands
      any_big |= fill[l] != 0;
      if (stats.at<int>(l, cv::CC_STAT_AREA) > stats.at<int>(largest, cv::CC_STAT_AREA)) largest = l;
    }
    if (!any_big) fill[largest] = 1;
  }
  cv::Mat out(mask.size(), CV_8UC1);
  for (int y = 0; y < mask.rows; ++y) {
    const int* lab = labels.ptr<int>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < mask.cols; ++x) o[x] = fill[lab[x]] ? 255 : 0;
  }
  mask = out;
  return true;
}

bool cut_at_depth_edges(cv::Mat& mask, const cv::Mat& depth, cv::Point seed, const DepthCutOptions& o) {
  require(mask.type() == CV_8UC1, "sam::cut_at_depth_edges", "expects a CV_8UC1 mask");
  require(depth.type() == CV_16UC1 && depth.size() == mask.size(), "sam::cut_at_depth_edges",
          "depth must be CV_16UC1 of the mask's size");
  const int W = mask.cols, H = mask.rows;
  auto in = [&](int x, int y) { return mask.at<uint8_t>(y, x) != 0; };
  auto d = [&](int x, int y) { return int(depth.at<uint16_t>(y, x)); };
  auto joined = [&](int da, int db) { return pipeline::depths_agree(da, db, o.abs_mm, o.rel); };
  // Label the 4-connected parts of the valid-depth mask pixels (edges across a depth step removed).
  std::vector<int> label(size_t(W) * H, -1), sizes;
  std::vector<int> stack;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const size_t p = size_t(y) * W + x;
      if (!in(x, y) || d(x, y) == 0 || label[p] >= 0) continue;
      const int l = int(sizes.size());
      sizes.push_back(0);
      label[p] = l, stack.assign(1, int(p));
      while (!stack.empty()) {
        const int q = stack.back();
        stack.pop_back();
        ++sizes[l];
        const int qx = q % W, qy = q / W, dq = d(qx, qy);
        const int nx[4] = {qx - 1, qx + 1, qx, qx}, ny[4] = {qy, qy, qy - 1, qy + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
          const size_t r = size_t(ny[k]) * W + nx[k];
          if (label[r] >= 0 || !in(nx[k], ny[k])) continue;
          const int dr = d(nx[k], ny[k]);
          if (dr == 0 || !joined(dq, dr)) continue;
          label[r] = l, stack.push_back(int(r));
        }
      }
    }
  if (sizes.empty()) return false;
  int keep = -1;
  if (seed.x >= 0 && seed.y >= 0 && seed.x < W && seed.y < H) keep = label[size_t(seed.y) * W + seed.x];
  if (keep < 0) keep = int(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  // The kept part, then the mask pixels without depth reachable from it through pixels without depth.
  cv::Mat out = cv::Mat::zeros(H, W, CV_8UC1);
  stack.clear();
  for (int p = 0; p < W * H; ++p)
    if (label[p] == keep) out.data[p] = 255, stack.push_back(p);
  while (!stack.empty()) {
    const int q = stack.back();
    stack.pop_back();
    const int qx = q % W, qy = q / W;
    const int nx[4] = {qx - 1, qx + 1, qx, qx}, ny[4] = {qy, qy, qy - 1, qy + 1};
    for (int k = 0; k < 4; ++k) {
      if (nx[k] < 0 || ny[k] < 0 || nx[k] >= W || ny[k] >= H) continue;
      const int r = ny[k] * W + nx[k];
      if (out.data[r] || !in(nx[k], ny[k]) || d(nx[k], ny[k]) != 0) continue;
      out.data[r] = 255, stack.push_back(r);
    }
  }
  const bool changed = cv::countNonZero(out != (mask != 0)) > 0;
  mask = out;
  return changed;
}

}  // namespace esam::sam
