#include "pipeline/frame_input.h"

#include <filesystem>

#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "io/image_limits.h"

namespace esam::pipeline {

namespace {

uint64_t splitmix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

void fill_input(PreparedFrame& out, const io::PointCloud& points, std::vector<int32_t> superpoints, int32_t m) {
  out.input.xyz = points.xyz;
  out.input.rgb.resize(points.rgb.size());
  model::normalize_colors(points.rgb.data(), out.input.rgb.data(), points.size());
  out.input.superpoints = std::move(superpoints);
  out.input.num_superpoints = m;
  out.rgb255 = points.rgb;
}

// gt/frames/<kind>/<name>.png beside the sequence (esam synth), looked up at each point's pixel.
std::vector<int64_t> pixel_ground_truth(const io::Sequence& seq, const std::string& kind, const PreparedFrame& f) {
  const std::string path = seq.dir + "/gt/frames/" + kind + "/" + f.name + ".png";
  if (f.skipped || f.pixels.empty() || !std::filesystem::exists(path)) return {};
  const cv::Mat img = io::read_image(path, cv::IMREAD_UNCHANGED);
  require(!img.empty(), "prepare_sequence_frame", path + ": unreadable ground-truth image");
  require((img.type() == CV_16UC1 || img.type() == CV_8UC1) && img.cols == f.width && img.rows == f.height,
          "prepare_sequence_frame",
          path + ": ground truth must be an 8- or 16-bit single-channel " + std::to_string(f.width) + "x" +
              std::to_string(f.height) + " image");
  cv::Mat ids;
  img.convertTo(ids, CV_32S);
  std::vector<int64_t> out(f.pixels.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = ids.ptr<int32_t>()[f.pixels[i]];
  return out;
}

}  // namespace

uint64_t frame_seed(uint64_t seed, size_t index) { return splitmix64(splitmix64(seed) + index); }
uint64_t kmeans_seed(uint64_t seed, size_t index) { return splitmix64(frame_seed(seed, index) ^ 0x6b6d65616e73ull); }

PreparedFrame prepare_rgbd_frame(const io::RgbdImages& img, const io::Intrinsics& K, const io::Pose& pose,
                                 double depth_scale, double max_depth, const MaskSet& masks_in, const FrameOptions& o,
                                 size_t index) {
  require(o.num_points > 0, "prepare_rgbd_frame", "num_points must be positive");
  require(img.width > 0 && img.height > 0 && img.depth.size() == size_t(img.width) * img.height &&
              img.rgb.size() == img.depth.size() * 3,
          "prepare_rgbd_frame", "depth / colour buffers do not match the image size");
  PreparedFrame out;
  out.index = index;
  out.input.frame_index = index;
  if (!io::pose_is_finite(pose)) {
    out.skipped = true;
    out.skip_reason = "non-finite pose";
    return out;
  }
  MaskSet masks = masks_in;
  if (masks.masks.empty() && masks.width == 0 && masks.height == 0) masks.width = img.width, masks.height = img.height;
  require(masks.width == img.width && masks.height == img.height, "prepare_rgbd_frame",
          "masks are " + std::to_string(masks.width) + "x" + std::to_string(masks.height) + " but the frame is " +
              std::to_string(img.width) + "x" + std::to_string(img.height));
  out.num_masks = masks.masks.size();

  const io::PointCloud cloud =
      io::backproject(img.depth.data(), img.rgb.data(), img.width, img.height, K, pose, depth_scale, max_depth);
  out.valid_pixels = cloud.size();
  if (cloud.size() < o.min_valid_pixels) {
    out.skipped = true;
    out.skip_reason = std::to_string(cloud.size()) + " valid depth pixels, fewer than the minimum " +
                      std::to_string(o.min_valid_pixels);
    return out;
  }
  const io::PointCloud points =
      io::select_points(cloud, io::sample_indices(cloud.size(), o.num_points, frame_seed(o.seed, index)));
  SuperpointOptions sp = o.superpoints;
  sp.seed = kmeans_seed(o.seed, index);
  std::vector<int32_t> superpoints;
  const int32_t m = frame_superpoints(masks, points, sp, superpoints);
  fill_input(out, points, std::move(superpoints), m);
  out.pixels = points.pixel;
  out.width = img.width, out.height = img.height;
  return out;
}

PreparedFrame prepare_sequence_frame(const io::Sequence& seq, size_t index, MaskSource& source, const FrameOptions& o,
                                     const io::RgbdImages* decoded) {
  require(index < seq.frames.size(), "prepare_sequence_frame", seq.dir + " has no frame " + std::to_string(index));
  require(seq.format != "processed", "prepare_sequence_frame", seq.dir + " is processed (use prepare_processed_frame)");
  const io::FrameFiles& f = seq.frames[index];
  PreparedFrame out;
  if (!io::pose_is_finite(f.pose)) {
    out.index = index;
    out.input.frame_index = index;
    out.skipped = true;
    out.skip_reason = f.pose_source + ": non-finite pose";
  } else {
    const io::RgbdImages read = decoded ? io::RgbdImages{} : io::read_images(f);
    const io::RgbdImages& img = decoded ? *decoded : read;
    out = prepare_rgbd_frame(img, seq.K, f.pose, seq.depth_scale, seq.max_depth, source.masks_for(seq, index, img), o,
                             index);
    if (out.skipped) out.skip_reason = f.depth + ": " + out.skip_reason;
    out.notice = img.notice;
  }
  out.name = f.name;
  if (o.pixel_ground_truth) {
    out.gt_instance = pixel_ground_truth(seq, "instance", out);
    out.gt_semantic = pixel_ground_truth(seq, "semantic", out);
  }
  return out;
}

PreparedFrame prepare_processed_frame(const io::Sequence& seq, size_t index) {
  require(index < seq.frames.size(), "prepare_processed_frame", seq.dir + " has no frame " + std::to_string(index));
  const io::FrameFiles& f = seq.frames[index];
  io::ProcessedFrame frame = io::read_processed_frame(f);
  PreparedFrame out;
  out.index = index;
  out.input.frame_index = index;
  out.name = f.name;
  out.valid_pixels = frame.points.size();
  std::vector<int32_t> superpoints;
  const int32_t m = compact_ids(frame.superpoints, superpoints);
  fill_input(out, frame.points, std::move(superpoints), m);
  out.gt_instance = std::move(frame.instance);
  out.gt_semantic = std::move(frame.semantic);
  return out;
}

}  // namespace esam::pipeline
