#pragma once
// Posed RGB-D recordings on disk: layout detection, frame lists, poses and intrinsics, with clear errors
// that name the offending file. Layouts (spec §11 and the pipeline issue):
//   esam    color/<i>.jpg|png, depth/<i>.png (uint16), pose/<i>.txt (4×4 camera-to-world), intrinsic.txt
//           (3×3 or 4×4; the top-left 3×3 is used); frames sorted by integer name
//   redwood color/, depth/, trajectory.log (Open3D/Redwood); intrinsics from a camera JSON
//           (camera*.json, Open3D's column-major intrinsic_matrix), the flags, or the PrimeSense defaults
//   tum     rgb.txt, depth.txt, groundtruth.txt (timestamps associated within 20 ms, quaternion poses,
//           depth ÷ 5000)
//   processed  ESAM's preprocessed frames (spec §2.2): points/<i>.bin (float32 N×6 xyz rgb, world
//           frame, already sampled), super_points/<i>.bin (int64 N), optional instance_mask/<i>.bin and
//           semantic_mask/<i>.bin (int64 N); no images, poses or intrinsics (see io/processed.h)
#include <optional>
#include <string>
#include <vector>

#include "io/rgbd.h"

namespace esam::io {

struct SequenceOptions {
  std::string format;                   // "" = detect; esam | redwood | tum | processed
  std::optional<Intrinsics> intrinsics;  // overrides the file's
  std::optional<double> depth_scale;     // metres per depth unit; default 1e-3 (esam, redwood), 2e-4 (tum)
  size_t every = 1;                      // keep every n-th frame
  size_t max_frames = 0;                 // 0 = all
  double max_depth = kNoMaxDepth;        // metres; deeper pixels are dropped at back-projection
};

struct FrameFiles {
  std::string color, depth;
  Pose pose{};
  std::string pose_source;  // file (and line) the pose came from, for error messages
  std::string name;         // the frame's file stem ("17", a TUM timestamp): mask files are named after it
  // processed layout only ("" otherwise; instance_mask / semantic_mask "" when the folder is absent)
  std::string points, super_points, instance_mask, semantic_mask;
};

struct Sequence {
  std::string dir, format;
  Intrinsics K;
  std::string intrinsics_source;
  double depth_scale = 1e-3;
  double max_depth = kNoMaxDepth;
  std::vector<FrameFiles> frames;
  std::vector<std::string> warnings;  // e.g. default intrinsics used
};

// Throws esam::Error naming the folder or file on: a missing folder, an unknown layout, missing
// intrinsics (esam layout), malformed pose / intrinsics / list files, frames without a pose.
Sequence open_sequence(const std::string& dir, const SequenceOptions& options = {});

struct RgbdImages {
  int width = 0, height = 0;
  std::vector<uint16_t> depth;  // width × height
  std::vector<uint8_t> rgb;     // width × height × 3
};

// Reads one frame's images; errors name the file: unreadable image, depth not 16-bit single channel,
// colour and depth of different sizes, empty depth (no pixel > 0).
RgbdImages read_images(const FrameFiles& frame);

// Frame i of the sequence as a world-frame point cloud (read_images + backproject with the sequence's
// max_depth; points keep their pixel index); throws on a non-finite pose and on a processed sequence.
PointCloud load_frame_points(const Sequence& seq, size_t i);

// True when every entry of the pose is finite (frames with a non-finite pose are skipped with a warning).
bool pose_is_finite(const Pose& pose);

}  // namespace esam::io
