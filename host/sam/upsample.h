#pragma once
// SAM's postprocess_masks on the host: low-res logits L×L (L = 4 × the embedding grid) →
// bilinear (align_corners=False, half-pixel centres, no antialias, as torch.nn.functional.interpolate)
// to S×S → crop to the un-padded resized_height × resized_width → bilinear to H×W.
// Both resizes are separable linear maps, so the composition is applied as one tap table per axis
// (at most 4 taps from L into the output along each axis): the S×S intermediate is never built.
#include <vector>

#include <opencv2/core.hpp>

#include "sam/model_frame.h"

namespace esam::sam {

class LogitUpsampler {
 public:
  // Throws esam::Error when low_res < 1.
  LogitUpsampler(const ModelFrame& frame, int low_res);

  const ModelFrame& frame() const { return frame_; }
  int low_res() const { return low_res_; }
  // Full-resolution logits (CV_32FC1, height × width) of one L×L row-major logit image.
  cv::Mat logits(const float* low_res_logits) const;
  // The binary mask logit > threshold (CV_8UC1, 255 inside).
  cv::Mat mask(const float* low_res_logits, float threshold) const;

 private:
  struct Taps {
    std::vector<int> first;       // per output index: first input index
    std::vector<int> count;       // number of taps (≤ 4), consecutive input indices
    std::vector<double> weights;  // 4 per output index
  };
  static Taps compose(int low_res, int size, int crop, int out);

  ModelFrame frame_;
  int low_res_;
  Taps rows_, cols_;
};

// One bilinear resize as torch's F.interpolate(mode="bilinear", align_corners=False) computes it, on a
// row-major CV_32FC1 image (the reference for the composed form above and for tests).
cv::Mat resize_bilinear_half_pixel(const cv::Mat& in, int out_height, int out_width);

}  // namespace esam::sam
