#pragma once
// Posed RGB-D recordings on disk: layout detection, frame lists, poses and intrinsics, with clear errors
// that name the offending file. Layouts (spec §11 and the pipeline issue):
//   esam    color/<i>.jpg|png, depth/<i>.png (uint16), pose/<i>.txt (4×4 camera-to-world), intrinsic.txt
//           (3×3 or 4×4; the top-left 3×3 is used); frames sorted by integer name
//   redwood color/, depth/, trajectory.log (Open3D/Redwood); intrinsics from a camera JSON
//           (camera*.json, Open3D's column-major intrinsic_matrix), the flags, or the PrimeSense defaults
//   tum     rgb.txt, depth.txt, groundtruth.txt (timestamps associated within 20 ms, quaternion poses,
//           depth ÷ 5000)
#include <optional>
#include <string>
#include <vector>

#include "io/rgbd.h"

namespace esam::io {

struct SequenceOptions {
  std::string format;                   // "" = detect; esam | redwood | tum
  std::optional<Intrinsics> intrinsics;  // overrides the file's
  std::optional<double> depth_scale;     // metres per depth unit; default 1e-3 (esam, redwood), 2e-4 (tum)
  size_t every = 1;                      // keep every n-th frame
  size_t max_frames = 0;                 // 0 = all
};

struct FrameFiles {
  std::string color, depth;
  Pose pose{};
  std::string pose_source;  // file (and line) the pose came from, for error messages
};

struct Sequence {
  std::string dir, format;
  Intrinsics K;
  std::string intrinsics_source;
  double depth_scale = 1e-3;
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

// Frame i of the sequence as a world-frame point cloud (read_images + backproject); throws on a
// non-finite pose.
PointCloud load_frame_points(const Sequence& seq, size_t i);

// True when every entry of the pose is finite (frames with a non-finite pose are skipped with a warning).
bool pose_is_finite(const Pose& pose);

}  // namespace esam::io
