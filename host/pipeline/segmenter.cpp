#include "pipeline/segmenter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc/segmentation.hpp>

#include "esam/error.h"
#include "pipeline/depth_agreement.h"

namespace esam::pipeline {

namespace {

// Union–find over pixels; the smaller index becomes the root so that roots are deterministic.
struct DisjointSets {
  std::vector<int32_t> parent;
  explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int32_t find(int32_t x) {
    while (parent[size_t(x)] != x) x = parent[size_t(x)] = parent[size_t(parent[size_t(x)])];
    return x;
  }
  void unite(int32_t a, int32_t b) {
    a = find(a), b = find(b);
    if (a != b) parent[size_t(std::max(a, b))] = std::min(a, b);
  }
};

}  // namespace

MaskSet segment_rgbd(const io::RgbdImages& img, double depth_scale, const SegmenterOptions& o) {
  const int w = img.width, h = img.height;
  require(w > 0 && h > 0, "segment_rgbd", "empty image");
  require(img.depth.size() == size_t(w) * h && img.rgb.size() == size_t(w) * h * 3, "segment_rgbd",
          "depth / colour buffers do not match the image size");
  require(depth_scale > 0, "segment_rgbd", "depth_scale must be positive");

  // Colour segmentation at the working resolution, labels scaled back to full resolution.
  cv::Mat rgb(h, w, CV_8UC3);
  std::copy(img.rgb.begin(), img.rgb.end(), rgb.ptr<uint8_t>());
  const double scale = o.max_width > 0 && w > o.max_width ? double(o.max_width) / w : 1.0;
  cv::Mat work = rgb;
  if (scale < 1.0)
    cv::resize(rgb, work, cv::Size(std::max(1, int(std::lround(w * scale))), std::max(1, int(std::lround(h * scale)))),
               0, 0, cv::INTER_AREA);
  const int min_size = std::max(1, int(std::lround(o.min_size * scale * scale)));
  auto graph = cv::ximgproc::segmentation::createGraphSegmentation(o.sigma, o.k, min_size);
  cv::Mat labels;
  graph->processImage(work, labels);
  require(labels.type() == CV_32SC1 && labels.size() == work.size(), "segment_rgbd", "unexpected segmentation output");
  if (scale < 1.0) {
    cv::Mat full;
    cv::resize(labels, full, rgb.size(), 0, 0, cv::INTER_NEAREST);
    labels = full;
  }

  // Split every colour segment where the depth jumps (or is missing): 4-neighbours join only when they
  // share a colour segment and both depths are valid and agree.
  auto depth_ok = [&](size_t a, size_t b) {
    const uint16_t da = img.depth[a], db = img.depth[b];
    if (da == 0 || db == 0) return false;
    return depths_agree(da * depth_scale, db * depth_scale, o.depth_jump_m, o.depth_jump_rel);
  };
  DisjointSets sets(size_t(w) * h);
  for (int v = 0; v < h; ++v) {
    const int32_t* row = labels.ptr<int32_t>(v);
    const int32_t* below = v + 1 < h ? labels.ptr<int32_t>(v + 1) : nullptr;
    for (int u = 0; u < w; ++u) {
      const size_t p = size_t(v) * w + u;
      if (u + 1 < w && row[u] == row[u + 1] && depth_ok(p, p + 1)) sets.unite(int32_t(p), int32_t(p + 1));
      if (below && row[u] == below[u] && depth_ok(p, p + w)) sets.unite(int32_t(p), int32_t(p + w));
    }
  }

  // Parts with depth, at least min_pixels large, numbered by their first pixel.
  const int min_pixels = o.min_pixels > 0 ? o.min_pixels : std::max(64, w * h / 2000);
  std::vector<int32_t> size(size_t(w) * h, 0);
  for (size_t p = 0; p < size.size(); ++p)
    if (img.depth[p]) ++size[size_t(sets.find(int32_t(p)))];
  std::vector<int32_t> mask_of(size.size(), -1);
  MaskSet out{w, h, {}};
  for (size_t p = 0; p < size.size(); ++p) {
    if (!img.depth[p]) continue;
    const size_t root = size_t(sets.find(int32_t(p)));
    if (size[root] < min_pixels) continue;
    if (mask_of[root] < 0) {
      mask_of[root] = int32_t(out.masks.size());
      out.masks.push_back(cv::Mat::zeros(h, w, CV_8UC1));
    }
    out.masks[size_t(mask_of[root])].data[p] = 255;
  }
  return out;
}

MaskSet SegmenterSource::masks_for(const io::Sequence& seq, size_t, const io::RgbdImages& images) {
  return segment_rgbd(images, seq.depth_scale, options_);
}

}  // namespace esam::pipeline
