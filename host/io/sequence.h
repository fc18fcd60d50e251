#pragma once
// Posed RGB-D recordings on disk: layout detection, frame lists, poses and intrinsics, with clear errors
// that name the offending file. Layouts (docs/inference.md §11):
//   esam    color/<i>.jpg|png, depth/<i>.png (uint16), pose/<i>.txt (4×4 camera-to-world), intrinsic.txt
//           (3×3 or 4×4; the top-left 3×3 is used); frames sorted by integer name
//   redwood color/, depth/, trajectory.log (Open3D/Redwood); intrinsics from a camera JSON
//           (camera*.json, Open3D's column-major intrinsic_matrix), the flags, or the PrimeSense defaults
//   tum     rgb.txt, depth.txt, groundtruth.txt (timestamps associated within 20 ms, quaternion poses,
//           depth ÷ 5000)
//   processed  ESAM's preprocessed frames (docs/inference.md §2.2): points/<i>.bin (float32 N×6 xyz rgb, world
//           frame, already sampled), super_points/<i>.bin (int64 N), optional instance_mask/<i>.bin and
//           semantic_mask/<i>.bin (int64 N); no images, poses or intrinsics (see io/processed.h)
// Splits (many scenes in one folder ROOT), opened one scene at a time with SequenceOptions::scene:
//   processed split  ESAM's data/scannet200-mv layout: ROOT/points/<scene>/<i>.bin,
//           ROOT/super_points/<scene>/<i>.bin, optional ROOT/instance_mask/<scene>/ and
//           ROOT/semantic_mask/<scene>/ (each scene read as the processed layout above)
//   folder of recordings  every immediate sub-folder ROOT/<scene> that is a recording of one of the
//           layouts above (other sub-folders are ignored)
#include <optional>
#include <string>
#include <vector>

#include "io/rgbd.h"

namespace esam::io {

struct SequenceOptions {
  std::string format;                    // "" = detect; esam | redwood | tum | processed
  std::optional<Intrinsics> intrinsics;  // overrides the file's
  std::optional<double> depth_scale;     // metres per depth unit; default 1e-3 (esam, redwood), 2e-4 (tum)
  size_t every = 1;                      // keep every n-th frame
  size_t max_frames = 0;                 // 0 = all
  double max_depth = kNoMaxDepth;        // metres; deeper pixels are dropped at back-projection
  std::string scene;                     // "" = the folder is one recording; else the scene of a split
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
  std::string dir;    // the recording's folder: ROOT/<scene> in a folder of recordings, ROOT in a processed split
  std::string scene;  // the scene's name; for a single recording, its folder's name
  std::string format;
  Intrinsics K;
  std::string intrinsics_source;
  double depth_scale = 1e-3;
  double max_depth = kNoMaxDepth;
  std::vector<FrameFiles> frames;
  std::vector<std::string> warnings;  // e.g. default intrinsics used
};

// Throws esam::Error naming the folder or file on: a missing folder, an unknown layout, missing
// intrinsics (esam layout), malformed pose / intrinsics / list files, frames without a pose. With
// options.scene set, `dir` is a split (see list_scenes) and that scene is opened; a scene the split does
// not hold is an error naming the scene and the folder.
Sequence open_sequence(const std::string& dir, const SequenceOptions& options = {});

// The scene names of the split at `root`, sorted ascending (layouts above). Throws esam::Error naming the
// folder when: it does not exist, it is itself one recording, it holds no scene, or a processed split's
// scene has points/<scene>/ but no super_points/<scene>/.
std::vector<std::string> list_scenes(const std::string& root);

// "a,b,c" → {a, b, c} (a --scenes list); throws esam::Error naming `option` on an empty name.
std::vector<std::string> split_scene_names(const std::string& text, const char* option);

struct RgbdImages {
  int width = 0, height = 0;              // the depth's size, which the colour is brought to
  std::vector<uint16_t> depth;            // width × height
  std::vector<uint8_t> rgb;               // width × height × 3
  int color_width = 0, color_height = 0;  // the size of the colour file as read
  bool color_resized = false;             // the colour file's size differed from the depth's and was resized
  std::string notice;                     // one line for the user when the images were adapted ("" otherwise)
};

// Reads one frame's images. A colour image of another size than the depth (ScanNet's raw 1296×968 colour
// beside 640×480 depth) is resized to the depth's size with bilinear interpolation, as ESAM's
// preprocessing does (cv2.resize), and `notice` says so. Errors name the file: unreadable image, depth
// not 16-bit single channel, colour whose aspect ratio differs from the depth's by more than 5 %, empty
// depth (no pixel > 0).
RgbdImages read_images(const FrameFiles& frame);

// Frame i of the sequence as a world-frame point cloud (read_images + backproject with the sequence's
// max_depth; points keep their pixel index); throws on a non-finite pose and on a processed sequence.
PointCloud load_frame_points(const Sequence& seq, size_t i);

// True when every entry of the pose is finite (frames with a non-finite pose are skipped with a warning).
bool pose_is_finite(const Pose& pose);

}  // namespace esam::io
