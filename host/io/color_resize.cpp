#include "io/color_resize.h"

#include <cmath>

#include <opencv2/imgproc.hpp>

namespace esam::io {

bool color_fits_depth(cv::Size color, cv::Size depth) {
  const double color_aspect = double(color.width) / color.height, depth_aspect = double(depth.width) / depth.height;
  return std::abs(color_aspect / depth_aspect - 1.0) <= 0.05;
}

cv::Mat resize_color_to_depth(const cv::Mat& color, cv::Size depth, std::string& notice) {
  cv::Mat resized;
  cv::resize(color, resized, depth, 0, 0, cv::INTER_LINEAR);
  notice = "colour " + size_text(color.size()) + " resized to the depth's " + size_text(depth);
  return resized;
}

std::string size_text(cv::Size size) { return std::to_string(size.width) + "x" + std::to_string(size.height); }

}  // namespace esam::io
