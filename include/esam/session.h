#pragma once
/// @file
/// The online session: RGB-D frames go in one at a time; each becomes points and superpoints (from the
/// frame's 2D masks), is segmented into 3D instances (the learned ESAM network, or the training-free
/// geometric baseline without weights) and merged into the scene's instances on a 2 cm voxel map.
///
///   esam::Device device;                                    // the best Vulkan device
///   esam::Session session({.weights = "models/esam-small.safetensors"}, device);
///   esam::Recording rec("my_recording");
///   for (size_t i = 0; i < rec.size(); ++i) session.push(rec, i);
///   for (const esam::Instance& inst : session.instances()) ...
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "esam/device.h"
#include "esam/export.h"
#include "esam/recording.h"
#include "esam/types.h"

namespace esam {

/// What a Session runs: the segmenter, the 2D mask source for frames without masks, the merging rule.
struct SessionConfig {
  /// ESAM / ESAM-E weights (.safetensors in the official state_dict layout, or a converted checkpoint);
  /// "" = the geometric baseline (superpoints as instances, merged by voxel overlap and box IoU).
  std::string weights;
  /// Where the 2D masks of a frame pushed without its own come from:
  /// "segmenter" (the built-in classical segmenter, colour and depth edges), "sam" (SAM — MobileSAM's
  /// encoder and SAM's decoder — on the device; needs sam_weights or the installed ones), or "auto" (SAM
  /// when its weights are installed, else the segmenter).
  std::string masks = "segmenter";
  std::string sam_weights;          ///< "" = the installed SAM weights (ESAM_SAM_WEIGHTS, models/sam/)
  std::string merge;                ///< "" = learned with weights, geometric without; or "learned" / "geometric"
  size_t points = 20000;            ///< points sampled per frame (ESAM's N)
  uint64_t seed = 0;                ///< run seed: the same input, seed and device give bit-identical output
  std::optional<double> max_depth;  ///< metres; deeper pixels are dropped
};

/// The online session. Not thread-safe: one thread at a time per session and per Device (esam/device.h).
class ESAM_API Session {
 public:
  /// Loads and checks the weights and opens what the configuration needs.
  /// @param config  the segmenter, mask source and merging rule
  /// @param device  the device for the network, the learned merging rule and SAM; when it is not given and
  ///                one of them is needed, the best device is opened (the geometric baseline needs none)
  /// @throws esam::Error missing or corrupt weights (naming the file and every bad key), an unknown mask
  ///                source or merge rule, SAM requested without its weights, no usable device
  explicit Session(const SessionConfig& config = {}, std::optional<Device> device = std::nullopt);
  ~Session();
  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;

  /// Pushes one frame: points, superpoints, the frame's instances, merged into the scene.
  /// @param frame  views of the caller's buffers, read before push returns
  /// @return what the frame did; a frame ESAM cannot use (a non-finite pose, fewer than 100 depth pixels,
  ///         an empty depth) comes back with skipped = true and changes nothing
  /// @throws esam::Error on buffers that cannot be right — null depth, sizes ≤ 0 or over 64 megapixels,
  ///         colour of another aspect ratio, non-positive focal lengths or depth scale, both mask forms,
  ///         a negative mask label — and the session is then unchanged
  FrameReport push(const Frame& frame);
  /// Pushes frame i of a recording (any layout, processed frames included), with the recording's masks
  /// when it has a mask folder, else the session's mask source. Gives the same result as `esam run`.
  /// @throws esam::Error naming the file on unreadable or inconsistent images, masks or processed files
  FrameReport push(const Recording& recording, size_t i);

  /// The scene's instances after the last frame, in descending score (ties: smaller id first).
  std::vector<Instance> instances() const;
  /// The map points (one per occupied 2 cm voxel) and each point's instance.
  SceneMap scene() const;
  /// Writes what `esam run` writes into out_dir (created if missing): points.bin, instance_points.bin,
  /// instances.json, instances.ply, render.png, summary.json. The files are staged and renamed at the end,
  /// so a failure leaves an earlier run's files whole.
  /// @throws esam::Error when no frame has been merged yet, or naming the file on a write error
  void write(const std::string& out_dir) const;

  /// Forgets the scene and the network's memory (a new sequence).
  void reset();
  /// Switches to the learned network with these weights (and the learned merging rule unless the
  /// configuration asked for "geometric"), opening the best device if the session has none, and starts a
  /// new sequence.
  /// @throws esam::Error as the constructor does; the session is then unchanged
  void load_weights(const std::string& path);

  size_t frames_pushed() const;     ///< frames pushed since the start or the last reset, skipped ones included
  size_t frames_merged() const;     ///< of those, the frames merged into the scene
  std::string segmenter() const;    ///< "learned (esam-e, PATH)" or "geometric (superpoints as instances)"
  std::string mask_source() const;  ///< the source used for frames pushed without masks
  std::string device_name() const;  ///< "" when no device was needed

 private:
  struct Impl;
  static std::unique_ptr<Impl> make_impl(const SessionConfig& config, std::optional<Device> device);
  std::unique_ptr<Impl> impl_;
};

}  // namespace esam
