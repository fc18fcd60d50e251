#include "synth/fake_sam.h"

#include <algorithm>
#include <map>
#include <set>

#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "synth/rng.h"
#include "synth/scene.h"

namespace esam::synth {

const std::vector<std::string>& mask_preset_names() {
  static const std::vector<std::string> names = {"oracle", "sam-like", "fastsam-like"};
  return names;
}

MaskPreset mask_preset(const std::string& name) {
  MaskPreset p;
  p.name = name;
  if (name == "oracle") {
    p.oracle = true;
  } else if (name == "sam-like") {
    p.p_miss = 0.08, p.min_area = 0.0008, p.p_part = 0.35, p.p_nest = 0.5, p.p_merge = 0.1, p.boundary_px = 2;
    p.p_bleed = 0.3, p.bleed_px = 3, p.blob_factor = 1, p.p_stuff = 0.8, p.p_false_alarm = 0.2;
  } else if (name == "fastsam-like") {
    p.p_miss = 0.15, p.min_area = 0.002, p.p_part = 0.15, p.p_nest = 0.2, p.p_merge = 0.3, p.boundary_px = 3;
    p.p_bleed = 0.5, p.bleed_px = 4, p.blob_factor = 4, p.p_stuff = 0.6, p.p_false_alarm = 0.3;
  } else {
    fail("fake_sam", "unknown mask preset '" + name + "' (oracle, sam-like, fastsam-like)");
  }
  return p;
}

namespace {

cv::Mat where_equal(const std::vector<uint16_t>& img, int w, int h, uint16_t value) {
  cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
  for (size_t i = 0; i < img.size(); ++i)
    if (img[i] == value) m.data[i] = 255;
  return m;
}

cv::Mat disk(int r) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}); }

class Emitter {
 public:
  Emitter(const GtFrame& gt, const MaskPreset& p, Rng& rng) : gt_(gt), p_(p), rng_(rng) {
    depth_ = cv::Mat(gt.height, gt.width, CV_32FC1, const_cast<float*>(gt.depth.data())).clone();
  }

  // Boundary noise, bleeding and blobbing, then the area test.
  void emit(cv::Mat m) {
    const int r = rng_.integer(-p_.boundary_px, p_.boundary_px);
    if (r > 0) cv::dilate(m, m, disk(r));
    if (r < 0) cv::erode(m, m, disk(-r));
    if (rng_.chance(p_.p_bleed)) bleed(m);
    if (p_.blob_factor > 1) {
      cv::Mat small;
      cv::resize(m, small, {std::max(1, m.cols / p_.blob_factor), std::max(1, m.rows / p_.blob_factor)}, 0, 0,
                 cv::INTER_AREA);
      cv::resize(small, m, m.size(), 0, 0, cv::INTER_LINEAR);
      cv::threshold(m, m, 127, 255, cv::THRESH_BINARY);
    }
    if (cv::countNonZero(m) >= min_pixels()) out.push_back(m);
  }
  double min_pixels() const { return std::max(1.0, p_.min_area * gt_.width * gt_.height); }
  std::vector<cv::Mat> out;

 private:
  // Grows the mask by bleed_px onto pixels that lie behind it (> 10 cm farther than the nearest mask
  // pixel around them), as a mask bleeding across a depth edge onto the background.
  void bleed(cv::Mat& m) {
    cv::Mat near(depth_.size(), CV_32FC1, cv::Scalar(1e9f));
    depth_.copyTo(near, m);
    cv::erode(near, near, disk(p_.bleed_px));  // min filter: nearest mask depth around each pixel
    cv::Mat grown;
    cv::dilate(m, grown, disk(p_.bleed_px));
    for (int i = 0; i < m.rows * m.cols; ++i)
      if (grown.data[i] && !m.data[i] && depth_.ptr<float>()[i] > near.ptr<float>()[i] + 0.1f) m.data[i] = 255;
  }
  const GtFrame& gt_;
  const MaskPreset& p_;
  Rng& rng_;
  cv::Mat depth_;
};

template <class T>
void shuffle(std::vector<T>& v, Rng& rng) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[size_t(rng.integer(0, int(i) - 1))]);
}

}  // namespace

std::vector<cv::Mat> fake_sam_masks(const GtFrame& gt, const MaskPreset& p, uint64_t seed) {
  Rng rng(seed);
  const int w = gt.width, h = gt.height;
  // Visible instances with their visible parts, and visible stuff classes / surfaces (ordered maps:
  // the output must not depend on hash-table order).
  std::map<uint16_t, std::set<uint16_t>> parts_of;
  std::set<uint8_t> stuff_classes;
  std::set<uint16_t> stuff_parts;
  for (size_t i = 0; i < gt.instance.size(); ++i) {
    if (gt.instance[i])
      parts_of[gt.instance[i]].insert(gt.part[i]);
    else if (gt.part[i])
      stuff_classes.insert(gt.semantic[i]), stuff_parts.insert(gt.part[i]);
  }
  std::vector<cv::Mat> masks;
  if (p.oracle) {
    for (const auto& [inst, parts] : parts_of) masks.push_back(where_equal(gt.instance, w, h, inst));
    for (uint8_t c : stuff_classes) {
      cv::Mat m(h, w, CV_8UC1, cv::Scalar(0));
      for (size_t i = 0; i < gt.semantic.size(); ++i)
        if (gt.semantic[i] == c && !gt.instance[i]) m.data[i] = 255;
      masks.push_back(m);
    }
    shuffle(masks, rng);
    return masks;
  }

  // Touching instance pairs (4-neighbourhood) with the length of their shared boundary.
  std::map<std::pair<uint16_t, uint16_t>, int> contact;
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const uint16_t a = gt.instance[size_t(v) * w + u];
      if (!a) continue;
      for (const auto& [du, dv] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (u + du >= w || v + dv >= h) continue;
        const uint16_t b = gt.instance[size_t(v + dv) * w + u + du];
        if (b && b != a) ++contact[{std::min(a, b), std::max(a, b)}];
      }
    }

  Emitter em(gt, p, rng);
  std::vector<uint16_t> order;
  for (const auto& [inst, parts] : parts_of) order.push_back(inst);
  shuffle(order, rng);
  std::set<uint16_t> consumed;
  for (uint16_t inst : order) {
    if (consumed.count(inst)) continue;
    consumed.insert(inst);
    const cv::Mat whole = where_equal(gt.instance, w, h, inst);
    if (cv::countNonZero(whole) < em.min_pixels() || rng.chance(p.p_miss)) continue;
    if (rng.chance(p.p_merge)) {
      uint16_t best = 0;
      int best_len = 0;
      for (const auto& [pair, len] : contact) {
        const uint16_t other = pair.first == inst ? pair.second : pair.second == inst ? pair.first : 0;
        if (other && !consumed.count(other) && len > best_len) best = other, best_len = len;
      }
      if (best) {
        consumed.insert(best);
        em.emit(whole | where_equal(gt.instance, w, h, best));
        continue;
      }
    }
    std::vector<cv::Mat> parts;
    for (uint16_t part : parts_of[inst]) {
      cv::Mat m = where_equal(gt.part, w, h, part);
      if (cv::countNonZero(m) >= em.min_pixels()) parts.push_back(m);
    }
    if (parts.size() >= 2 && rng.chance(p.p_part)) {
      for (auto& m : parts) em.emit(m);
      if (rng.chance(p.p_nest)) em.emit(whole);
    } else {
      em.emit(whole);
    }
  }
  for (uint16_t part : stuff_parts)
    if (rng.chance(p.p_stuff)) em.emit(where_equal(gt.part, w, h, part));
  if (!stuff_parts.empty() && rng.chance(p.p_false_alarm)) {
    // A blob (a stain, a shadow) on stuff: an ellipse cut to stuff pixels.
    cv::Mat blob(h, w, CV_8UC1, cv::Scalar(0));
    const cv::Point c(rng.integer(0, w - 1), rng.integer(0, h - 1));
    const cv::Size axes(std::max(2, int(w * rng.uniform(0.03, 0.12))), std::max(2, int(h * rng.uniform(0.03, 0.12))));
    cv::ellipse(blob, c, axes, rng.uniform(0, 180), 0, 360, cv::Scalar(255), cv::FILLED);
    for (size_t i = 0; i < gt.instance.size(); ++i)
      if (gt.instance[i] || !gt.part[i]) blob.data[i] = 0;
    em.emit(blob);
  }
  masks = std::move(em.out);
  shuffle(masks, rng);
  return masks;
}

}  // namespace esam::synth
