#pragma once
/// @file
/// Recordings on disk, in the layouts `esam run` reads, and splits of many scenes. A Recording lists the
/// frames; Session::push(recording, i) runs one, and frame(i) hands an RGB-D frame's images to the caller.
///   - esam: color/<i>.jpg|png, depth/<i>.png (16-bit), pose/<i>.txt (4×4 camera-to-world), intrinsic.txt
///   - redwood: color/, depth/, trajectory.log; intrinsics from camera*.json or the PrimeSense defaults
///   - tum: rgb.txt, depth.txt, groundtruth.txt
///   - processed: ESAM's preprocessed frames, points/<i>.bin and super_points/<i>.bin (no images)
/// A split is a folder of scenes: ESAM's processed split (points/<scene>/<i>.bin, super_points/<scene>/…)
/// or a folder whose subfolders are recordings.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "esam/export.h"
#include "esam/types.h"

namespace esam {

/// How to open a recording.
struct RecordingOptions {
  std::string format;     ///< "" = detect; esam | redwood | tum | processed
  std::string scene;      ///< "" = the path is one recording; else a scene of the split at the path
  std::string masks;      ///< "" = none; a folder of per-frame mask files (label PNGs or folders of binary PNGs)
  size_t every = 1;       ///< keep every n-th frame
  size_t max_frames = 0;  ///< 0 = all
  std::optional<double> depth_scale;     ///< metres per depth unit; default 1e-3 (tum: 2e-4)
  std::optional<double> max_depth;       ///< metres; deeper pixels are dropped
  std::optional<Intrinsics> intrinsics;  ///< overrides the recording's
};

/// An RGB-D frame read from a recording, owning its images (view() refers to them).
struct ESAM_API RecordedFrame {
  std::string name;
  int width = 0, height = 0;    ///< depth size; the colour has been resized to it when it differed
  std::vector<uint8_t> color;   ///< height × width × 3
  std::vector<uint16_t> depth;  ///< height × width
  double depth_scale = 1e-3;
  Intrinsics K;
  Pose pose{};
  bool has_masks = false;      ///< the recording has a mask folder (num_masks may still be 0 for this frame)
  std::vector<uint8_t> masks;  ///< num_masks × height × width, 255 = inside (from RecordingOptions::masks)
  int num_masks = 0;
  std::vector<std::string> notices;
  Frame view() const;
};

/// A recording on disk. Distinct Recordings may be used from different threads.
class ESAM_API Recording {
 public:
  /// Opens the recording, or options.scene of the split, at `path`.
  /// @throws esam::Error naming the folder or file: no such folder, an unknown layout, missing intrinsics,
  ///         malformed pose or list files, a scene the split does not have, a mask folder that is not one
  explicit Recording(const std::string& path, const RecordingOptions& options = {});
  ~Recording();
  Recording(Recording&&) noexcept;
  Recording& operator=(Recording&&) noexcept;

  /// The scenes of the split at `root`, sorted.
  /// @throws esam::Error when root is missing, is itself one recording, or holds no scene
  static std::vector<std::string> scenes(const std::string& root);

  size_t size() const;         ///< frames kept (after every / max_frames)
  std::string format() const;  ///< the layout read
  std::string scene() const;   ///< the scene name (the folder's name for one recording)
  std::string path() const;    ///< the recording's folder
  std::string frame_name(size_t i) const;
  bool has_images() const;                    ///< false for the processed layout
  Intrinsics intrinsics() const;              ///< RGB-D layouts
  std::vector<std::string> warnings() const;  ///< e.g. default intrinsics were used
  /// Frame i's images, camera, pose, and masks when a mask folder was given.
  /// @throws esam::Error naming the file on unreadable or inconsistent images, and for the processed
  ///         layout (which has no images: use Session::push)
  RecordedFrame frame(size_t i) const;

  struct Impl;
  const Impl& impl() const { return *impl_; }  ///< internal: the library's access to the opened recording

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace esam
