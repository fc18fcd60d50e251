#pragma once
// One recording frame → the network input (docs/inference.md §2.1, §2.3, §11): back-projection, seeded sampling to N
// points, 2D masks → superpoints, colour normalisation. Frames ESAM could not process (non-finite pose,
// too few valid pixels) come back marked as skipped with the reason, for the caller to report.
#include <cstdint>
#include <string>
#include <vector>

#include "esam/model/frame_io.h"
#include "io/processed.h"
#include "io/sequence.h"
#include "pipeline/mask_source.h"
#include "pipeline/superpoints.h"

namespace esam::pipeline {

struct FrameOptions {
  size_t num_points = 20000;      // N, ESAM's fixed per-frame point count
  size_t min_valid_pixels = 100;  // fewer back-projected pixels → frame skipped (< npoint_thr: no instance possible)
  uint64_t seed = 0;              // run seed; each frame derives its own sampling and k-means seeds from it
  SuperpointOptions superpoints;  // its seed is replaced by the frame's
  bool pixel_ground_truth = false;  // read per-pixel GT images when the sequence has them (only dumps use them)
};

struct PreparedFrame {
  size_t index = 0;  // position in the sequence
  std::string name;  // FrameFiles::name
  bool skipped = false;
  std::string skip_reason;        // set when skipped (names the file / pose source)
  model::FrameInput input;        // empty when skipped
  std::vector<float> rgb255;      // N×3 colours 0–255 of the same points (for the outputs)
  std::vector<int32_t> pixels;    // N: v · width + u of each point's pixel (RGB-D frames; empty otherwise)
  int32_t width = 0, height = 0;  // image size of `pixels`
  size_t valid_pixels = 0;        // back-projected pixels before sampling (RGB-D frames)
  size_t num_masks = 0;           // 2D masks the source gave (RGB-D frames)
  std::string notice;             // io::RgbdImages::notice of the frame (e.g. colour resized), "" otherwise
  // Per-point GT: processed frames with GT folders, or (with FrameOptions::pixel_ground_truth) RGB-D frames
  // whose sequence has per-pixel GT images (esam synth's gt/frames/{instance,semantic}/NAME.png, 8 or 16
  // bits); else empty.
  std::vector<int64_t> gt_instance, gt_semantic;
};

// The per-frame seed of frame `index` under run seed `seed` (splitmix64 of both), and of its k-means.
uint64_t frame_seed(uint64_t seed, size_t index);
uint64_t kmeans_seed(uint64_t seed, size_t index);

// From images already read (the stream path: pose and intrinsics given per frame). Throws esam::Error
// when the masks' size differs from the images'.
PreparedFrame prepare_rgbd_frame(const io::RgbdImages& images, const io::Intrinsics& K, const io::Pose& pose,
                                 double depth_scale, double max_depth, const MaskSet& masks,
                                 const FrameOptions& options, size_t index);

// Frame `index` of an RGB-D sequence (esam / redwood / tum): reads the images (or takes `decoded`, the
// same frame's io::read_images, when the caller read them ahead), asks `masks` for the frame's masks (not
// asked when the pose is non-finite), prepare_rgbd_frame. Image and mask-file errors throw esam::Error
// naming the file.
PreparedFrame prepare_sequence_frame(const io::Sequence& seq, size_t index, MaskSource& masks,
                                     const FrameOptions& options, const io::RgbdImages* decoded = nullptr);

// Frame `index` of a processed sequence: the stored points and superpoints as they are (no sampling;
// ids compacted if not contiguous), colours normalised, GT copied. Errors as io::read_processed_frame.
PreparedFrame prepare_processed_frame(const io::Sequence& seq, size_t index);

}  // namespace esam::pipeline
