#pragma once
// Colour images of another size than their depth (ScanNet: 1296×968 colour, 640×480 depth) are resized
// onto the depth, as ESAM's own preprocessing does, when the two can frame the same view.
#include <string>

#include <opencv2/core.hpp>

namespace esam::io {

// True when the aspect ratios agree within 5 % (ScanNet's 1296×968 against 640×480 differs by 0.4 %).
bool color_fits_depth(cv::Size color, cv::Size depth);

// `color` resized to `depth` with bilinear interpolation (cv2.resize's default), and the one-line notice
// "colour WxH resized to the depth's WxH".
cv::Mat resize_color_to_depth(const cv::Mat& color, cv::Size depth, std::string& notice);

// "WxH"
std::string size_text(cv::Size size);

}  // namespace esam::io
