#include "api/frame_check.h"

#include <cmath>

#include <opencv2/core.hpp>

#include "esam/error.h"
#include "io/color_resize.h"
#include "pipeline/mask_files.h"

namespace esam::api {

namespace {

void check_size(int w, int h, const char* what) {
  require(w > 0 && h > 0, "Session::push", std::string(what) + " size " + io::size_text({w, h}) + " is not positive");
  require((long long)w * h <= kMaxPixels, "Session::push",
          std::string(what) + " of " + io::size_text({w, h}) + " is larger than " + std::to_string(kMaxPixels >> 20) +
              " megapixels");
}

}  // namespace

io::RgbdImages frame_images(const Frame& f, std::vector<std::string>& notices) {
  require(f.depth != nullptr, "Session::push", "the frame has no depth image");
  check_size(f.width, f.height, "depth");
  require(std::isfinite(f.K.fx) && std::isfinite(f.K.fy) && f.K.fx > 0 && f.K.fy > 0, "Session::push",
          "intrinsics: focal lengths must be positive and finite");
  require(std::isfinite(f.K.cx) && std::isfinite(f.K.cy), "Session::push", "intrinsics: principal point is not finite");
  require(std::isfinite(f.depth_scale) && f.depth_scale > 0, "Session::push", "depth_scale must be positive");
  require(!(f.masks && f.mask_labels), "Session::push", "give masks or mask_labels, not both");
  require(f.num_masks >= 0 && (f.num_masks == 0 || f.masks), "Session::push",
          "num_masks is " + std::to_string(f.num_masks) + " but masks is " + (f.masks ? "set" : "null"));

  io::RgbdImages img;
  img.width = f.width;
  img.height = f.height;
  const size_t n = size_t(f.width) * size_t(f.height);
  img.depth.assign(f.depth, f.depth + n);
  if (!f.color) {
    img.rgb.assign(3 * n, 0);
    return img;
  }
  check_size(f.color_width, f.color_height, "colour");
  if (f.color_width == f.width && f.color_height == f.height) {
    img.rgb.assign(f.color, f.color + 3 * n);
    return img;
  }
  const cv::Size color_size(f.color_width, f.color_height), depth_size(f.width, f.height);
  require(io::color_fits_depth(color_size, depth_size), "Session::push",
          "colour " + io::size_text(color_size) + " and depth " + io::size_text(depth_size) +
              " differ in aspect ratio by more than 5 %: they cannot frame the same view");
  const cv::Mat color(color_size, CV_8UC3, const_cast<uint8_t*>(f.color));
  std::string notice;
  const cv::Mat resized = io::resize_color_to_depth(color, depth_size, notice);
  img.rgb.assign(resized.data, resized.data + 3 * n);
  notices.push_back(notice);
  return img;
}

pipeline::MaskSet frame_masks(const Frame& f) {
  pipeline::MaskSet set;
  set.width = f.width;
  set.height = f.height;
  const size_t plane = size_t(f.width) * size_t(f.height);
  if (f.masks) {
    for (int k = 0; k < f.num_masks; ++k)
      set.masks.emplace_back(f.height, f.width, CV_8UC1, const_cast<uint8_t*>(f.masks + size_t(k) * plane));
    return set;
  }
  for (size_t p = 0; p < plane; ++p)
    require(f.mask_labels[p] >= 0, "Session::push", "mask_labels holds a negative label");
  return pipeline::masks_from_labels(cv::Mat(f.height, f.width, CV_32SC1, const_cast<int32_t*>(f.mask_labels)));
}

}  // namespace esam::api
