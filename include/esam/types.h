#pragma once
/// @file
/// The plain data of the public API: a camera, one RGB-D frame as the caller holds it (views, no copies),
/// the instances a session returns and the scene map they index. Only standard headers.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace esam {

/// Pinhole intrinsics of the depth image, in pixels (u = column, v = row, no half-pixel offset).
struct Intrinsics {
  double fx = 0, fy = 0, cx = 0, cy = 0;
};

/// Camera-to-world 4×4 rigid transform, row-major, metres.
using Pose = std::array<double, 16>;

/// One posed RGB-D frame as views into the caller's buffers; nothing is copied until Session::push reads
/// it, and the buffers may be reused as soon as push returns. Rows are packed (no padding).
struct Frame {
  /// 8-bit RGB, color_height × color_width × 3. May be null (the points are then black and the built-in
  /// 2D segmenter works on depth alone). A colour image of another size than the depth is resized to the
  /// depth's size (bilinear, as ESAM does for ScanNet's 1296×968 colour); FrameReport::notices says so.
  const uint8_t* color = nullptr;
  int color_width = 0, color_height = 0;
  /// 16-bit depth, height × width, in units of depth_scale metres (0 = no measurement).
  const uint16_t* depth = nullptr;
  int width = 0, height = 0;
  double depth_scale = 1e-3;  ///< metres per depth unit (1e-3: millimetres, ScanNet's and most sensors')
  Intrinsics K;               ///< of the depth image
  Pose pose{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  /// Optional 2D masks at the depth's size, in one of two forms (at most one may be given):
  ///   masks:       num_masks × height × width bytes, non-zero = inside; masks may overlap (SAM's output);
  ///                non-null with num_masks = 0 says the frame has no masks (none are made for it)
  ///   mask_labels: height × width int32 label image, 0 = no mask, k > 0 = inside mask k
  /// With neither, the session's own mask source makes them (SessionConfig::masks).
  const uint8_t* masks = nullptr;
  int num_masks = 0;
  const int32_t* mask_labels = nullptr;
  std::string name;  ///< for messages and outputs; "" = the frame's position in the stream
};

/// One object instance of the scene, as the session returns it after the latest frame.
struct Instance {
  uint32_t id = 0;                           ///< stable across frames: the instance's registration index
  float score = 0;                           ///< the model's confidence (running mean over the frames that saw it)
  int32_t label = 0;                         ///< class label (class-aware models; 0 otherwise)
  std::vector<uint32_t> points;              ///< indices into SceneMap points, ascending, unique
  std::array<float, 6> box{};                ///< x1, y1, z1, x2, y2, z2: axis-aligned box of its map points (metres)
  uint32_t first_frame = 0, last_frame = 0;  ///< merged-frame counters of its first and latest observation
  /// Position in the model's own output order (the merger's returned view: registration order up to
  /// ESAM's cap of returned instances, by score above it), which ScanNet's evaluator visits predictions in.
  uint32_t model_order = 0;
};

/// The scene's map: one point per occupied 2 cm voxel (voxel centre's mean position and colour), and for
/// each point the instance that shows it.
struct SceneMap {
  std::vector<float> xyz;    ///< P × 3, metres, world frame
  std::vector<uint8_t> rgb;  ///< P × 3
  /// P: id of the best-scoring instance containing the point (Instance::id), −1 for none.
  std::vector<int64_t> instance;
  size_t size() const { return xyz.size() / 3; }
};

/// What one push did.
struct FrameReport {
  size_t index = 0;  ///< position in the stream
  std::string name;
  bool skipped = false;  ///< a frame ESAM cannot use (non-finite pose, too little depth): nothing changed
  std::string skip_reason;
  size_t points = 0;  ///< points the network saw
  size_t masks = 0, superpoints = 0;
  size_t frame_instances = 0;                          ///< instances the frame produced
  size_t matched = 0, added = 0;                       ///< of those: merged into existing instances / new
  size_t instances = 0;                                ///< instances stored after the frame
  size_t map_points = 0;                               ///< occupied voxels after the frame
  std::vector<std::pair<std::string, double>> stages;  ///< wall milliseconds per stage
  double total_ms = 0;
  std::vector<std::string> notices;  ///< e.g. the colour image was resized to the depth's size
};

}  // namespace esam
