#include "pipeline/mask_files.h"

#include <algorithm>
#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "esam/error.h"
#include "io/color_resize.h"
#include "io/image_limits.h"

namespace fs = std::filesystem;

namespace esam::pipeline {

namespace {

// The size masks are read at, and the colour file's size they may also come at (0 × 0 = none).
struct MaskSize {
  int width, height;
  int color_width = 0, color_height = 0;
};

// A mask drawn on the colour before it was resized is brought to the frame the same way; nearest
// neighbour keeps label values and binary masks exact.
cv::Mat to_frame_size(const fs::path& path, const cv::Mat& m, const MaskSize& size) {
  if (m.cols == size.width && m.rows == size.height) return m;
  const bool at_color_size = size.color_width > 0 && m.cols == size.color_width && m.rows == size.color_height;
  if (!at_color_size) {
    std::string what =
        "mask is " + io::size_text(m.size()) + " but the frame is " + io::size_text({size.width, size.height});
    if (size.color_width > 0)
      what += " (its colour " + io::size_text({size.color_width, size.color_height}) + " before resizing)";
    fail(path.string(), what);
  }
  cv::Mat resized;
  cv::resize(m, resized, cv::Size(size.width, size.height), 0, 0, cv::INTER_NEAREST);
  return resized;
}

cv::Mat read_png(const fs::path& path, const MaskSize& size, bool allow_16bit) {
  if (!fs::exists(path)) fail(path.string(), "missing mask file");
  cv::Mat m = io::read_image(path.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) fail(path.string(), "cannot read the mask image");
  const bool ok_type = m.type() == CV_8UC1 || (allow_16bit && m.type() == CV_16UC1);
  if (!ok_type)
    fail(path.string(), allow_16bit ? "a label mask must be a single-channel 16-bit or 8-bit PNG"
                                    : "a binary mask must be a single-channel 8-bit PNG");
  return to_frame_size(path, m, size);
}

MaskSet label_masks(const fs::path& path, const MaskSize& size) {
  cv::Mat labels;
  read_png(path, size, true).convertTo(labels, CV_32SC1);
  return masks_from_labels(labels);
}

MaskSet binary_masks(const fs::path& dir, const MaskSize& size) {
  if (!fs::is_directory(dir)) fail(dir.string(), "missing mask folder for this frame");
  std::map<long long, fs::path> files;  // k → path, in integer order
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string stem = e.path().stem().string();
    if (e.path().extension() != ".png") continue;
    if (stem.empty() || !std::all_of(stem.begin(), stem.end(), ::isdigit))
      fail(e.path().string(), "mask files must be named <k>.png with k = 0, 1, …");
    files.emplace(std::stoll(stem), e.path());
  }
  MaskSet set{size.width, size.height, {}};
  for (const auto& [k, path] : files) {
    cv::Mat m = read_png(path, size, false);
    set.masks.push_back(m != 0);  // 0 / 255
  }
  return set;
}

}  // namespace

MaskSet masks_from_labels(const cv::Mat& labels) {
  const int width = labels.cols, height = labels.rows;
  std::map<int32_t, cv::Mat> by_label;  // ordered by label value
  for (int v = 0; v < height; ++v) {
    const int32_t* row = labels.ptr<int32_t>(v);
    for (int u = 0; u < width; ++u) {
      if (row[u] == 0) continue;
      cv::Mat& m = by_label[row[u]];
      if (m.empty()) m = cv::Mat::zeros(height, width, CV_8UC1);
      m.at<uint8_t>(v, u) = 255;
    }
  }
  MaskSet set{width, height, {}};
  for (auto& [label, m] : by_label) set.masks.push_back(m);
  return set;
}

MaskFileLayout detect_mask_layout(const std::string& dir) {
  if (!fs::is_directory(dir)) fail(dir, "no such mask folder");
  bool folders = false, pngs = false;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.is_directory())
      folders = true;
    else if (e.path().extension() == ".png")
      pngs = true;
  }
  if (folders && pngs) fail(dir, "holds both per-frame folders and .png files: cannot tell the mask layout");
  if (!folders && !pngs) fail(dir, "empty mask folder: expected <frame>.png label images or <frame>/<k>.png folders");
  return folders ? MaskFileLayout::binary : MaskFileLayout::label;
}

MaskSet read_frame_masks(const std::string& dir, MaskFileLayout layout, const std::string& stem, int width, int height,
                         int color_width, int color_height) {
  require(width > 0 && height > 0, "read_frame_masks", "frame size must be positive");
  const MaskSize size{width, height, color_width, color_height};
  if (layout == MaskFileLayout::label) return label_masks(fs::path(dir) / (stem + ".png"), size);
  return binary_masks(fs::path(dir) / stem, size);
}

MaskFileSource::MaskFileSource(std::string dir) : dir_(std::move(dir)), layout_(detect_mask_layout(dir_)) {}
MaskFileSource::MaskFileSource(std::string dir, MaskFileLayout layout) : dir_(std::move(dir)), layout_(layout) {
  if (!fs::is_directory(dir_)) fail(dir_, "no such mask folder");
}

std::string MaskFileSource::name() const {
  return std::string(layout_ == MaskFileLayout::label ? "label PNGs " : "binary mask folders ") + dir_;
}

MaskSet MaskFileSource::masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) {
  require(index < seq.frames.size(), "MaskFileSource", seq.dir + " has no frame " + std::to_string(index));
  const int color_width = images.color_resized ? images.color_width : 0;
  const int color_height = images.color_resized ? images.color_height : 0;
  return read_frame_masks(dir_, layout_, seq.frames[index].name, images.width, images.height, color_width,
                          color_height);
}

}  // namespace esam::pipeline
