#include "eval/mask_quality.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "io/image_limits.h"
#include "io/sequence.h"
#include "pipeline/mask_files.h"
#include "pipeline/segmenter.h"

namespace fs = std::filesystem;

namespace esam::eval {

const char* mask_class_name(MaskClass c) {
  switch (c) {
    case MaskClass::whole:
      return "whole";
    case MaskClass::part:
      return "part";
    case MaskClass::stuff:
      return "stuff";
    default:
      return "mixed";
  }
}

FrameMaskQuality frame_mask_quality(const pipeline::MaskSet& set, const cv::Mat& gt_in, const MaskQualityOptions& o) {
  require(gt_in.type() == CV_16UC1 || gt_in.type() == CV_8UC1, "mask quality",
          "ground-truth instance image must be 16- or 8-bit single channel");
  cv::Mat gt = gt_in;
  if (gt.type() == CV_8UC1) gt_in.convertTo(gt, CV_16UC1);
  const int W = gt.cols, H = gt.rows;
  int max_id = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) max_id = std::max(max_id, int(gt.at<uint16_t>(y, x)));
  std::vector<int> object_pixels(size_t(max_id) + 1, 0);
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) ++object_pixels[gt.at<uint16_t>(y, x)];

  FrameMaskQuality f;
  f.masks = int(set.masks.size());
  std::vector<double> best_iou(size_t(max_id) + 1, 0.0);
  std::vector<int> inter(size_t(max_id) + 1);
  for (size_t k = 0; k < set.masks.size(); ++k) {
    const cv::Mat& m = set.masks[k];
    require(m.type() == CV_8UC1 && m.cols == W && m.rows == H, "mask quality",
            "mask " + std::to_string(k) + " is not CV_8UC1 of the ground truth's size " + std::to_string(W) + "x" +
                std::to_string(H));
    std::fill(inter.begin(), inter.end(), 0);
    int area = 0;
    for (int y = 0; y < H; ++y) {
      const uint8_t* mr = m.ptr<uint8_t>(y);
      const uint16_t* gr = gt.ptr<uint16_t>(y);
      for (int x = 0; x < W; ++x)
        if (mr[x]) ++area, ++inter[gr[x]];
    }
    double top_iou = 0, top_inside = 0;
    for (int id = 1; id <= max_id; ++id) {
      if (inter[id] == 0) continue;
      const double iou = double(inter[id]) / (area + object_pixels[id] - inter[id]);
      best_iou[id] = std::max(best_iou[id], iou);
      top_iou = std::max(top_iou, iou);
      top_inside = std::max(top_inside, double(inter[id]) / area);
    }
    MaskClass c = MaskClass::mixed;
    if (area == 0)
      c = MaskClass::mixed;
    else if (top_iou >= o.match_iou)
      c = MaskClass::whole;
    else if (top_inside >= o.part_inside)
      c = MaskClass::part;
    else if (double(inter[0]) / area > o.stuff_fraction)
      c = MaskClass::stuff;
    f.mask_classes.push_back(c);
    ++f.classes[int(c)];
  }
  for (int id = 1; id <= max_id; ++id) {
    if (object_pixels[id] < o.min_visible_pixels || object_pixels[id] == 0) continue;
    ++f.visible_objects;
    if (best_iou[id] >= o.match_iou) ++f.found, f.found_iou_sum += best_iou[id];
  }
  return f;
}

double MaskQuality::masks_per_frame() const { return frames.empty() ? 0.0 : double(masks) / frames.size(); }
double MaskQuality::found_fraction() const { return visible_objects ? double(found) / visible_objects : 0.0; }
double MaskQuality::class_fraction(MaskClass c) const { return masks ? double(classes[int(c)]) / masks : 0.0; }
double MaskQuality::mean_found_iou() const {
  double s = 0;
  for (const auto& f : frames) s += f.found_iou_sum;
  return found ? s / found : 0.0;
}

MaskQuality aggregate_mask_quality(std::vector<FrameMaskQuality> frames, const MaskQualityOptions& options) {
  MaskQuality q;
  q.options = options;
  for (const auto& f : frames) {
    q.masks += f.masks, q.visible_objects += f.visible_objects, q.found += f.found;
    for (int c = 0; c < 4; ++c) q.classes[c] += f.classes[c];
  }
  q.frames = std::move(frames);
  return q;
}

std::string gt_instance_dir(const std::string& scene) {
  if (!fs::is_directory(scene)) fail(scene, "no such scene folder");
  for (const fs::path p : {fs::path(scene) / "gt" / "frames" / "instance", fs::path(scene) / "frames" / "instance"})
    if (fs::is_directory(p)) return p.string();
  fail(scene, "no ground-truth instance images (expected gt/frames/instance/<frame>.png, as `esam synth` writes)");
}

namespace {

// Frame stems of the instance folder, integers in numeric order first, then the rest by name.
std::vector<std::string> frame_stems(const std::string& dir) {
  std::vector<std::string> stems;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".png") stems.push_back(e.path().stem().string());
  if (stems.empty()) fail(dir, "no ground-truth instance images (<frame>.png)");
  auto numeric = [](const std::string& s) { return !s.empty() && std::all_of(s.begin(), s.end(), ::isdigit); };
  std::sort(stems.begin(), stems.end(), [&](const std::string& a, const std::string& b) {
    const bool na = numeric(a), nb = numeric(b);
    if (na != nb) return na;
    if (na && a.size() != b.size()) return a.size() < b.size();
    return a < b;
  });
  return stems;
}

cv::Mat read_gt_instance(const fs::path& path) {
  cv::Mat m = io::read_image(path.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) fail(path.string(), "cannot read the ground-truth instance image");
  if (m.type() != CV_16UC1 && m.type() != CV_8UC1)
    fail(path.string(), "ground-truth instance image must be a single-channel 16-bit PNG");
  return m;
}

}  // namespace

MaskQuality evaluate_mask_quality(const std::string& mask_spec, const std::string& scene, const MaskQualityOptions& o) {
  const std::string inst_dir = gt_instance_dir(scene);
  const auto stems = frame_stems(inst_dir);
  const bool segmenter = mask_spec == "segmenter";
  pipeline::MaskFileLayout layout{};
  std::map<std::string, io::FrameFiles> frames_by_name;
  double depth_scale = 1e-3;
  if (segmenter) {
    // The recording is the scene folder (the parent when SCENE is its gt/ folder).
    const fs::path gt_dir = fs::path(inst_dir).parent_path().parent_path();
    const io::Sequence seq = io::open_sequence(gt_dir.parent_path().string());
    depth_scale = seq.depth_scale;
    for (const auto& f : seq.frames) frames_by_name[f.name] = f;
  } else {
    layout = pipeline::detect_mask_layout(mask_spec);
  }
  std::vector<FrameMaskQuality> frames;
  require(o.every >= 1, "--every", "must be at least 1");
  for (size_t si = 0; si < stems.size(); si += o.every) {
    const std::string& stem = stems[si];
    const cv::Mat gt = read_gt_instance(fs::path(inst_dir) / (stem + ".png"));
    pipeline::MaskSet set;
    if (segmenter) {
      const auto it = frames_by_name.find(stem);
      if (it == frames_by_name.end()) fail(scene, "the recording has no frame " + stem + " for its ground truth");
      const io::RgbdImages images = io::read_images(it->second);
      if (images.width != gt.cols || images.height != gt.rows)
        fail(it->second.depth,
             "frame size differs from the ground truth " + (fs::path(inst_dir) / (stem + ".png")).string());
      set = pipeline::segment_rgbd(images, depth_scale);
    } else {
      set = pipeline::read_frame_masks(mask_spec, layout, stem, gt.cols, gt.rows);
    }
    FrameMaskQuality f = frame_mask_quality(set, gt, o);
    f.frame = stem;
    frames.push_back(std::move(f));
  }
  MaskQuality q = aggregate_mask_quality(std::move(frames), o);
  q.source = segmenter ? "segmenter" : mask_spec;
  q.gt = inst_dir;
  return q;
}

std::string format_mask_quality(const MaskQuality& q) {
  char buf[1024];
  std::snprintf(
      buf, sizeof buf,
      "mask quality: %s\n  ground truth     %s (%zu frames, objects of >= %d visible pixels, match IoU >= %.2f)\n"
      "  masks per frame  %.2f (%d masks)\n"
      "  objects found    %.3f (%d of %d visible; mean IoU of the found %.3f)\n"
      "  masks            whole %.3f  part %.3f  stuff %.3f  mixed %.3f\n",
      q.source.c_str(), q.gt.c_str(), q.frames.size(), q.options.min_visible_pixels, q.options.match_iou,
      q.masks_per_frame(), q.masks, q.found_fraction(), q.found, q.visible_objects, q.mean_found_iou(),
      q.class_fraction(MaskClass::whole), q.class_fraction(MaskClass::part), q.class_fraction(MaskClass::stuff),
      q.class_fraction(MaskClass::mixed));
  return buf;
}

nlohmann::json mask_quality_json(const MaskQuality& q) {
  nlohmann::json j;
  j["source"] = q.source;
  j["gt"] = q.gt;
  j["options"] = {{"min_visible_pixels", q.options.min_visible_pixels},
                  {"match_iou", q.options.match_iou},
                  {"part_inside", q.options.part_inside},
                  {"stuff_fraction", q.options.stuff_fraction}};
  j["frames"] = q.frames.size();
  j["masks"] = q.masks;
  j["masks_per_frame"] = q.masks_per_frame();
  j["visible_objects"] = q.visible_objects;
  j["found"] = q.found;
  j["found_fraction"] = q.found_fraction();
  j["mean_found_iou"] = q.mean_found_iou();
  for (int c = 0; c < 4; ++c)
    j["classes"][mask_class_name(MaskClass(c))] = {{"count", q.classes[c]},
                                                   {"fraction", q.class_fraction(MaskClass(c))}};
  auto& per = j["per_frame"] = nlohmann::json::array();
  for (const auto& f : q.frames)
    per.push_back({{"frame", f.frame},
                   {"masks", f.masks},
                   {"visible_objects", f.visible_objects},
                   {"found", f.found},
                   {"whole", f.classes[0]},
                   {"part", f.classes[1]},
                   {"stuff", f.classes[2]},
                   {"mixed", f.classes[3]}});
  return j;
}

}  // namespace esam::eval
