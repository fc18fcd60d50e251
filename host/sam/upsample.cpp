#include "sam/upsample.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "esam/error.h"

namespace esam::sam {

namespace {

// torch's source index for align_corners=False: (dst + 0.5)·in/out − 0.5, clamped at 0; the two input
// taps i0 = floor(src), i1 = min(i0 + 1, in − 1) with weights 1 − λ, λ.
struct Tap2 {
  int i0, i1;
  double w0, w1;
};
Tap2 half_pixel_tap(int dst, int in, int out) {
  const double src = std::max(0.0, (dst + 0.5) * double(in) / out - 0.5);
  const int i0 = std::min(int(src), in - 1);
  const int i1 = i0 < in - 1 ? i0 + 1 : i0;
  const double l1 = src - i0;
  return {i0, i1, 1.0 - l1, l1};
}

}  // namespace

LogitUpsampler::Taps LogitUpsampler::compose(int low_res, int size, int crop, int out) {
  Taps t;
  t.first.resize(out), t.count.resize(out), t.weights.assign(size_t(out) * 4, 0.0);
  for (int o = 0; o < out; ++o) {
    std::map<int, double> w;                      // input index → weight
    const Tap2 a = half_pixel_tap(o, crop, out);  // into the cropped S-frame
    for (const auto& [ai, aw] : {std::pair{a.i0, a.w0}, std::pair{a.i1, a.w1}}) {
      const Tap2 b = half_pixel_tap(ai, low_res, size);  // S-frame index into L
      w[b.i0] += aw * b.w0;
      w[b.i1] += aw * b.w1;
    }
    const int lo = w.begin()->first, hi = w.rbegin()->first;
    require(hi - lo < 4, "LogitUpsampler", "more than 4 taps per output (internal)");
    t.first[o] = lo, t.count[o] = hi - lo + 1;
    for (const auto& [i, x] : w) t.weights[size_t(o) * 4 + size_t(i - lo)] = x;
  }
  return t;
}

LogitUpsampler::LogitUpsampler(const ModelFrame& frame, int low_res) : frame_(frame), low_res_(low_res) {
  require(low_res >= 1, "LogitUpsampler", "low-res size must be positive, got " + std::to_string(low_res));
  rows_ = compose(low_res, frame.size, frame.resized_height, frame.height);
  cols_ = compose(low_res, frame.size, frame.resized_width, frame.width);
}

cv::Mat LogitUpsampler::logits(const float* in) const {
  const int L = low_res_, H = frame_.height, W = frame_.width;
  // Only the low-res rows some output row reads.
  const int row_end = rows_.first.back() + rows_.count.back();
  std::vector<double> tmp(size_t(row_end) * W);
  for (int r = 0; r < row_end; ++r) {
    const float* src = in + size_t(r) * L;
    double* dst = tmp.data() + size_t(r) * W;
    for (int x = 0; x < W; ++x) {
      const double* w = &cols_.weights[size_t(x) * 4];
      const float* s = src + cols_.first[x];
      double acc = 0;
      for (int k = 0; k < cols_.count[x]; ++k) acc += w[k] * s[k];
      dst[x] = acc;
    }
  }
  cv::Mat out(H, W, CV_32FC1);
  for (int y = 0; y < H; ++y) {
    const double* w = &rows_.weights[size_t(y) * 4];
    const double* s = tmp.data() + size_t(rows_.first[y]) * W;
    float* dst = out.ptr<float>(y);
    for (int x = 0; x < W; ++x) {
      double acc = 0;
      for (int k = 0; k < rows_.count[y]; ++k) acc += w[k] * s[size_t(k) * W + x];
      dst[x] = float(acc);
    }
  }
  return out;
}

cv::Mat LogitUpsampler::mask(const float* in, float threshold) const {
  cv::Mat m = logits(in) > threshold;  // CV_8UC1, 0 / 255
  return m;
}

cv::Mat resize_bilinear_half_pixel(const cv::Mat& in, int out_height, int out_width) {
  require(in.type() == CV_32FC1 && !in.empty(), "resize_bilinear_half_pixel", "expects a non-empty CV_32FC1 image");
  require(out_height > 0 && out_width > 0, "resize_bilinear_half_pixel", "output size must be positive");
  cv::Mat out(out_height, out_width, CV_32FC1);
  for (int y = 0; y < out_height; ++y) {
    const Tap2 ty = half_pixel_tap(y, in.rows, out_height);
    for (int x = 0; x < out_width; ++x) {
      const Tap2 tx = half_pixel_tap(x, in.cols, out_width);
      const double top = tx.w0 * in.at<float>(ty.i0, tx.i0) + tx.w1 * in.at<float>(ty.i0, tx.i1);
      const double bot = tx.w0 * in.at<float>(ty.i1, tx.i0) + tx.w1 * in.at<float>(ty.i1, tx.i1);
      out.at<float>(y, x) = float(ty.w0 * top + ty.w1 * bot);
    }
  }
  return out;
}

}  // namespace esam::sam
