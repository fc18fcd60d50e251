#pragma once
// SAM's automatic mask generator ("everything" mode) on the host, from the mask decoder's outputs for a
// batch of single-point prompts: filters on the predicted IoU and the stability score, upsampling of the
// kept logits to the image (sam/upsample.h), suppression of duplicates, optional cut at depth edges and
// SAM's small-region clean-up. One crop (the whole image); no crop layers.
//
// Policies:
//   sam    SAM's own: every output (3 per prompt) passing both filters; box NMS ordered by predicted IoU;
//          then small-region removal and a second box NMS that prefers unchanged masks (as
//          segment_anything's postprocess_small_regions).
//   whole  per prompt only the largest passing output under max_area_fraction of the image (the "whole"
//          among SAM's whole / part / subpart
//          outputs; area counted on the low-res logits); containment-aware NMS visiting larger masks first,
//          so a mask mostly inside a kept larger one is dropped; then the same small-region step, with the
//          containment NMS again.
// The stability score is computed on the low-res logits restricted to the un-padded region (rows below
// ceil(resized_height · L / S), likewise columns), not at full resolution as SAM does: SAM upsamples
// every candidate (3 per prompt, 1.2 MB each at 640×480) before filtering, while here only kept masks are
// upsampled. `stability_at_full_resolution` restores SAM's order for measurements.
// Deterministic: every sort is stable and candidates start in (prompt, output) order.
#include <cstdint>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "pipeline/mask_source.h"
#include "sam/mask_filters.h"
#include "sam/mask_postprocess.h"
#include "sam/model_frame.h"

namespace esam::sam {

enum class MaskPolicy { sam, whole };
// "sam" / "whole"; throws esam::Error on another name.
MaskPolicy mask_policy(const std::string& name);
const char* mask_policy_name(MaskPolicy policy);

struct GeneratorOptions {
  MaskPolicy policy = MaskPolicy::sam;
  int points_per_side = 32;              // for grid prompts (sam/prompt_points.h), as SAM's default
  float pred_iou_thresh = 0.88f;         // keep predicted IoU > this
  float stability_score_thresh = 0.95f;  // keep stability ≥ this
  float stability_score_offset = 1.0f;
  float mask_threshold = 0.0f;  // logit > this is inside
  double box_nms_thresh = 0.7;  // IoU > this suppresses (torchvision's rule); mask IoU for `whole`
  double contain_thresh = 0.8;  // `whole`: intersection / own area ≥ this with a kept larger mask drops it
  // `whole`: outputs covering more than this fraction of the image are not candidates. SAM's largest
  // output for a click is often the whole frame (or all of the background), and as a container it would
  // suppress every object inside it.
  double max_area_fraction = 0.5;
  // Holes and islands smaller than this (pixels) are removed; 0 = off (SAM's default). 100 px at 640×480
  // (0.03 % of the image) removes speckle and sensor-hole fragments without touching any object the
  // evaluation counts (ESAM drops instances under 100 points).
  int min_mask_region_area = 100;
  bool stability_at_full_resolution = false;  // SAM's order (see above), for measurements
  bool depth_cut = false;                     // cut kept masks at depth edges (needs the depth image)
  DepthCutOptions depth_cut_options;
};

// The decoder's outputs for P single-point prompts (one image).
struct DecoderOutputs {
  int prompts = 0;                  // P
  int low_res = 0;                  // L (256 for the real model)
  std::vector<float> logits;        // [P, 3, L, L] the three multimask outputs' low-res logits
  std::vector<float> iou;           // [P, 3] predicted IoUs
  std::vector<cv::Point2f> points;  // [P] the prompt points in original pixels
};

// The generator's input from the decoder's four outputs per prompt (logits_all [P, 4, L, L], iou_all
// [P, 4], as esam/sam/sam_model.h returns them): the three multimask outputs, mask tokens 1..3.
DecoderOutputs multimask_outputs(int prompts, int low_res, const std::vector<float>& logits_all,
                                 const std::vector<float>& iou_all, std::vector<cv::Point2f> points);

struct GeneratedMask {
  cv::Mat mask;                  // CV_8UC1, height × width, 255 inside
  int prompt = -1, output = -1;  // index into the prompts, multimask output 0..2
  float predicted_iou = 0, stability = 0;
  int area = 0;  // pixels
  Box box;       // inclusive pixel bounds
};

struct GeneratorStats {
  int candidates = 0;            // P · 3
  int passed_iou = 0;            // predicted IoU > pred_iou_thresh
  int passed_stability = 0;      // ... and stability ≥ stability_score_thresh
  int selected = 0;              // after the per-prompt choice (`whole`; = passed_stability for `sam`)
  int after_nms = 0;             // after the first NMS
  int depth_cut_changed = 0;     // masks the depth cut changed
  int small_region_changed = 0;  // masks the small-region removal changed
  int kept = 0;                  // final
};

struct GeneratorResult {
  std::vector<GeneratedMask> masks;  // in NMS order (the policy's priority)
  GeneratorStats stats;
  // The masks as a frame's MaskSet (pipeline/mask_source.h), same order.
  pipeline::MaskSet mask_set(int width, int height) const;
};

// Throws esam::Error on inconsistent sizes (logits, iou or points not matching prompts and low_res) or,
// with options.depth_cut, a depth image that is not CV_16UC1 of the frame's size.
GeneratorResult generate_masks(const DecoderOutputs& outputs, const ModelFrame& frame,
                               const GeneratorOptions& options = {}, const cv::Mat& depth_mm = {});

// "sam: 256 candidates, 251 iou, 79 stable, 79 selected, 10 after NMS, 0 depth-cut, 2 cleaned, 10 kept".
std::string format_stats(const GeneratorStats& stats, MaskPolicy policy);

}  // namespace esam::sam
