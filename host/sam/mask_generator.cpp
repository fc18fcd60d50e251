#include "sam/mask_generator.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "esam/error.h"
#include "sam/upsample.h"

namespace esam::sam {

MaskPolicy mask_policy(const std::string& name) {
  if (name == "sam") return MaskPolicy::sam;
  if (name == "whole") return MaskPolicy::whole;
  fail("sam::mask_policy", "unknown mask policy '" + name + "' (expected sam or whole)");
}

const char* mask_policy_name(MaskPolicy p) { return p == MaskPolicy::sam ? "sam" : "whole"; }

DecoderOutputs multimask_outputs(int prompts, int low_res, const std::vector<float>& logits_all,
                                 const std::vector<float>& iou_all, std::vector<cv::Point2f> points) {
  const size_t LL = size_t(low_res) * size_t(low_res), P = size_t(prompts);
  require(prompts >= 0 && logits_all.size() == P * 4 * LL && iou_all.size() == P * 4 && points.size() == P,
          "sam::multimask_outputs", "expects [P, 4, L, L] logits, [P, 4] IoUs and P points");
  DecoderOutputs o;
  o.prompts = prompts;
  o.low_res = low_res;
  o.logits.reserve(P * 3 * LL);
  o.iou.reserve(P * 3);
  for (size_t p = 0; p < P; ++p)
    for (size_t k = 1; k < 4; ++k) {
      const auto first = logits_all.begin() + long((p * 4 + k) * LL);
      o.logits.insert(o.logits.end(), first, first + long(LL));
      o.iou.push_back(iou_all[p * 4 + k]);
    }
  o.points = std::move(points);
  return o;
}

pipeline::MaskSet GeneratorResult::mask_set(int width, int height) const {
  pipeline::MaskSet set{width, height, {}};
  for (const auto& m : masks) set.masks.push_back(m.mask);
  return set;
}

namespace {

struct Candidate {
  int prompt, output;
  float iou, stability;
  int low_res_area;
  cv::Mat full_logits;  // only with stability_at_full_resolution
};

void measure(GeneratedMask& m) {
  m.area = cv::countNonZero(m.mask);
  m.box = mask_box(m.mask);
}

// Indices of `masks` in the policy's NMS order and the kept ones after its suppression.
std::vector<int> suppress(const std::vector<GeneratedMask>& masks, const std::vector<float>& box_scores,
                          const GeneratorOptions& o) {
  if (o.policy == MaskPolicy::sam) {
    std::vector<Box> boxes;
    for (const auto& m : masks) boxes.push_back(m.box);
    return box_nms(boxes, box_scores, o.box_nms_thresh);
  }
  std::vector<int> order(masks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return masks[a].area > masks[b].area; });
  std::vector<cv::Mat> images;
  for (const auto& m : masks) images.push_back(m.mask);
  return containment_nms(images, order, o.box_nms_thresh, o.contain_thresh);
}

std::vector<GeneratedMask> pick(std::vector<GeneratedMask>& masks, const std::vector<int>& kept) {
  std::vector<GeneratedMask> out;
  for (int i : kept) out.push_back(std::move(masks[i]));
  return out;
}

}  // namespace

GeneratorResult generate_masks(const DecoderOutputs& in, const ModelFrame& frame, const GeneratorOptions& o,
                               const cv::Mat& depth) {
  const int P = in.prompts, L = in.low_res;
  require(P >= 0 && L >= 1, "sam::generate_masks", "prompts must be ≥ 0 and low_res ≥ 1");
  require(in.logits.size() == size_t(P) * 3 * L * L, "sam::generate_masks",
          "logits hold " + std::to_string(in.logits.size()) +
              " floats, expected P·3·L·L = " + std::to_string(size_t(P) * 3 * L * L));
  require(in.iou.size() == size_t(P) * 3, "sam::generate_masks", "iou must hold P·3 values");
  require(in.points.size() == size_t(P), "sam::generate_masks", "points must hold P points");
  if (o.depth_cut)
    require(depth.type() == CV_16UC1 && depth.cols == frame.width && depth.rows == frame.height, "sam::generate_masks",
            "depth_cut needs a CV_16UC1 depth image of the frame's size");

  const LogitUpsampler up(frame, L);
  // The low-res pixels that cover the un-padded image.
  const int valid_rows = std::min(L, int(std::ceil(double(frame.resized_height) * L / frame.size)));
  const int valid_cols = std::min(L, int(std::ceil(double(frame.resized_width) * L / frame.size)));
  auto logits_of = [&](int p, int k) { return in.logits.data() + (size_t(p) * 3 + k) * L * L; };

  GeneratorResult res;
  GeneratorStats& st = res.stats;
  std::vector<Candidate> passed;
  for (int p = 0; p < P; ++p)
    for (int k = 0; k < 3; ++k) {
      ++st.candidates;
      const float iou = in.iou[size_t(p) * 3 + k];
      if (o.pred_iou_thresh > 0 && !(iou > o.pred_iou_thresh)) continue;  // SAM skips a filter set to 0
      ++st.passed_iou;
      Candidate c{p, k, iou, 0.f, 0, {}};
      if (o.stability_at_full_resolution) {
        c.full_logits = up.logits(logits_of(p, k));
        const float* f = c.full_logits.ptr<float>();
        c.stability =
            stability_score(f, frame.width, frame.height, frame.width, o.mask_threshold, o.stability_score_offset);
      } else {
        c.stability =
            stability_score(logits_of(p, k), L, valid_rows, valid_cols, o.mask_threshold, o.stability_score_offset);
      }
      if (o.stability_score_thresh > 0 && !(c.stability >= o.stability_score_thresh)) continue;
      ++st.passed_stability;
      c.low_res_area = count_above(logits_of(p, k), L, valid_rows, valid_cols, o.mask_threshold);
      passed.push_back(std::move(c));
    }

  // `whole`: the largest passing output per prompt under max_area_fraction (ties: the lower output index).
  if (o.policy == MaskPolicy::whole) {
    std::vector<Candidate> best;
    const double max_area = o.max_area_fraction * double(valid_rows) * double(valid_cols);
    for (auto& c : passed) {
      if (double(c.low_res_area) > max_area) continue;
      if (!best.empty() && best.back().prompt == c.prompt) {
        if (c.low_res_area > best.back().low_res_area) best.back() = std::move(c);
      } else {
        best.push_back(std::move(c));
      }
    }
    passed = std::move(best);
  }
  st.selected = int(passed.size());

  std::vector<GeneratedMask> masks;
  for (auto& c : passed) {
    GeneratedMask m;
    m.mask = c.full_logits.empty() ? up.mask(logits_of(c.prompt, c.output), o.mask_threshold)
                                   : cv::Mat(c.full_logits > o.mask_threshold);
    m.prompt = c.prompt, m.output = c.output, m.predicted_iou = c.iou, m.stability = c.stability;
    measure(m);
    if (m.area > 0) masks.push_back(std::move(m));  // an empty mask has no box to suppress with
    c.full_logits.release();
  }
  std::vector<float> scores;
  for (const auto& m : masks) scores.push_back(m.predicted_iou);
  masks = pick(masks, suppress(masks, scores, o));
  st.after_nms = int(masks.size());

  const bool clean = o.min_mask_region_area > 0;
  if (o.depth_cut || clean) {
    std::vector<float> unchanged;
    for (auto& m : masks) {
      if (o.depth_cut) {
        const cv::Point2f pt = in.points[size_t(m.prompt)];
        const cv::Point seed(int(std::floor(pt.x)), int(std::floor(pt.y)));
        st.depth_cut_changed += cut_at_depth_edges(m.mask, depth, seed, o.depth_cut_options);
      }
      bool changed = false;
      if (clean) {
        changed = remove_small_regions(m.mask, o.min_mask_region_area, RegionMode::holes);
        changed = remove_small_regions(m.mask, o.min_mask_region_area, RegionMode::islands) || changed;
      }
      st.small_region_changed += changed;
      unchanged.push_back(changed ? 0.f : 1.f);
      measure(m);
    }
    // Drop masks emptied by the cut, then the second suppression (SAM: unchanged masks first).
    std::vector<GeneratedMask> nonempty;
    std::vector<float> nonempty_scores;
    for (size_t i = 0; i < masks.size(); ++i)
      if (masks[i].area > 0) nonempty.push_back(std::move(masks[i])), nonempty_scores.push_back(unchanged[i]);
    masks = pick(nonempty, suppress(nonempty, nonempty_scores, o));
  }
  st.kept = int(masks.size());
  res.masks = std::move(masks);
  return res;
}

std::string format_stats(const GeneratorStats& s, MaskPolicy policy) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%s: %d candidates, %d iou, %d stable, %d selected, %d after NMS, %d depth-cut, %d cleaned, %d kept",
                mask_policy_name(policy), s.candidates, s.passed_iou, s.passed_stability, s.selected, s.after_nms,
                s.depth_cut_changed, s.small_region_changed, s.kept);
  return buf;
}

}  // namespace esam::sam
