// SAM's preprocessing on the host (OpenCV resize, then the per-channel normalisation).
#include "sam/sam_preprocess.h"

#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

#include "esam/error.h"

namespace esam::sam {

SamInput preprocess_for_sam(const uint8_t* rgb, int width, int height, int img_size) {
  const char* where = "SAM preprocessing";
  require(rgb != nullptr && width > 0 && height > 0, where, "the image is empty");
  require(width >= 8 && height >= 8, where,
          "the image is " + std::to_string(width) + "x" + std::to_string(height) + " pixels; SAM needs at least 8x8");
  require(width <= 16384 && height <= 16384, where,
          "the image is " + std::to_string(width) + "x" + std::to_string(height) +
              " pixels; more than 16384 on a side is not supported (downscale it first)");
  SamInput in;
  in.width = width;
  in.height = height;
  in.size = img_size;
  const double scale = double(img_size) / double(std::max(width, height));
  in.resized_w = std::min(img_size, int(std::floor(width * scale + 0.5)));
  in.resized_h = std::min(img_size, int(std::floor(height * scale + 0.5)));
  const cv::Mat src(height, width, CV_8UC3, const_cast<uint8_t*>(rgb));
  cv::Mat resized;
  cv::resize(src, resized, cv::Size(in.resized_w, in.resized_h), 0, 0, cv::INTER_LINEAR);
  const float mean[3] = {123.675f, 116.28f, 103.53f}, stdv[3] = {58.395f, 57.12f, 57.375f};
  const size_t plane = size_t(img_size) * size_t(img_size);
  in.chw.assign(3 * plane, 0.f);
  for (int y = 0; y < in.resized_h; ++y) {
    const uint8_t* row = resized.ptr<uint8_t>(y);
    for (int x = 0; x < in.resized_w; ++x)
      for (int c = 0; c < 3; ++c)
        in.chw[size_t(c) * plane + size_t(y) * img_size + size_t(x)] = (float(row[3 * x + c]) - mean[c]) / stdv[c];
  }
  return in;
}

}  // namespace esam::sam
