#pragma once
// 2D mask quality against a synthetic scene's per-frame ground truth (`esam synth` writes
// gt/frames/instance/<frame>.png: uint16 instance numbers, 0 = stuff — floor, walls, ceiling — or
// nothing). Per frame, every visible object (≥ min_visible_pixels pixels in the frame) is found when
// some mask has IoU ≥ match_iou with it, and every mask is classified:
//   whole  IoU ≥ match_iou with one object (any object in the frame, however small)
//   part   ≥ part_inside of its pixels inside one object, IoU below match_iou
//   stuff  more than stuff_fraction of its pixels on instance 0 (stuff or nothing)
//   mixed  otherwise (also an empty mask)
// Aggregated over the frames: masks per frame, the found fraction of visible objects and the class
// fractions of all masks.
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "pipeline/mask_source.h"

namespace esam::eval {

struct MaskQualityOptions {
  int min_visible_pixels = 100;  // as ESAM's 100-point minimum for instances
  double match_iou = 0.5;
  double part_inside = 0.8;
  double stuff_fraction = 0.5;
  size_t every = 1;  // evaluate every n-th ground-truth frame (as `esam run --every`)
};

enum class MaskClass { whole = 0, part = 1, stuff = 2, mixed = 3 };
const char* mask_class_name(MaskClass c);

struct FrameMaskQuality {
  std::string frame;
  int masks = 0;
  int visible_objects = 0, found = 0;
  double found_iou_sum = 0;             // sum over found objects of their best IoU
  int classes[4] = {0, 0, 0, 0};        // by MaskClass
  std::vector<MaskClass> mask_classes;  // per mask, in the set's order
};

// One frame: `gt_instance` CV_16UC1 (or CV_8UC1) of the masks' size. Throws esam::Error on a size or
// type mismatch.
FrameMaskQuality frame_mask_quality(const pipeline::MaskSet& masks, const cv::Mat& gt_instance,
                                    const MaskQualityOptions& options = {});

struct MaskQuality {
  std::string source, gt;
  MaskQualityOptions options;
  std::vector<FrameMaskQuality> frames;
  int masks = 0, visible_objects = 0, found = 0;
  int classes[4] = {0, 0, 0, 0};
  double masks_per_frame() const;
  double found_fraction() const;             // 0 when no object is visible
  double class_fraction(MaskClass c) const;  // 0 without masks
  double mean_found_iou() const;             // mean best IoU of the found objects
};

MaskQuality aggregate_mask_quality(std::vector<FrameMaskQuality> frames, const MaskQualityOptions& options);

// The scene's ground-truth instance folder: SCENE/gt/frames/instance or (SCENE being gt/) SCENE/frames/instance.
// Throws esam::Error naming SCENE when neither exists.
std::string gt_instance_dir(const std::string& scene);

// Every frame of the scene's ground truth (gt/frames/instance/<stem>.png, ordered by integer stem)
// against the masks of `mask_spec`: a mask folder in the layouts of pipeline/mask_files.h, or
// "segmenter" (the built-in classical segmenter run on the scene's colour and depth). Throws
// esam::Error naming the file on a missing mask folder, a frame without a masks file, wrong sizes, or a
// scene without instance images.
MaskQuality evaluate_mask_quality(const std::string& mask_spec, const std::string& scene,
                                  const MaskQualityOptions& options = {});

std::string format_mask_quality(const MaskQuality& q);
nlohmann::json mask_quality_json(const MaskQuality& q);

}  // namespace esam::eval
