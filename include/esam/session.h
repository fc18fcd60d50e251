#pragma once
// The online session: RGB-D frames go in one at a time; each becomes points and superpoints (from the
// frame's 2D masks), is segmented into 3D instances (the learned ESAM network, or the training-free
// geometric baseline without weights) and merged into the scene's instances on a 2 cm voxel map.
//
//   esam::Device device;                                    // the best Vulkan device
//   esam::Session session({.weights = "models/esam-small.safetensors"}, device);
//   esam::Recording rec("my_recording");
//   for (size_t i = 0; i < rec.size(); ++i) session.push(rec, i);
//   for (const esam::Instance& inst : session.instances()) ...
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "esam/device.h"
#include "esam/export.h"
#include "esam/recording.h"
#include "esam/types.h"

namespace esam {

struct SessionConfig {
  // ESAM / ESAM-E weights (.safetensors in the official state_dict layout, or a converted checkpoint);
  // "" = the geometric baseline (superpoints as instances, merged by voxel overlap and box IoU).
  std::string weights;
  // Where the 2D masks of a frame pushed without its own come from:
  //   "segmenter"  the built-in classical segmenter (colour and depth edges)
  //   "sam"        SAM (MobileSAM encoder + SAM decoder) on the device; needs sam_weights or the installed ones
  //   "auto"       SAM when its weights are installed, else the segmenter
  std::string masks = "segmenter";
  std::string sam_weights;           // "" = the installed SAM weights (ESAM_SAM_WEIGHTS, models/sam/)
  std::string merge;                 // "" = learned with weights, geometric without; or "learned" / "geometric"
  size_t points = 20000;             // points sampled per frame (ESAM's N)
  uint64_t seed = 0;                 // run seed: same input, seed and device give bit-identical output
  std::optional<double> max_depth;   // metres; deeper pixels are dropped
};

class ESAM_API Session {
 public:
  // Loads and checks the weights and opens what the configuration needs. `device` is used for the network,
  // the learned merging rule and SAM; when it is not given and one of them is needed, the best device is
  // opened. Throws esam::Error: missing or corrupt weights (naming the file and every bad key), an unknown
  // mask source or merge rule, SAM requested without weights, no usable device.
  explicit Session(const SessionConfig& config = {}, std::optional<Device> device = std::nullopt);
  ~Session();
  Session(Session&&) noexcept;
  Session& operator=(Session&&) noexcept;

  // Pushes one frame (the buffers are read before push returns). Throws esam::Error on buffers that cannot
  // be right: null depth, sizes ≤ 0 or over 64 megapixels, a colour image of another aspect ratio,
  // non-positive focal lengths or depth scale, both mask forms given, a negative mask label; the session is
  // then unchanged. A frame ESAM cannot use (a non-finite pose, fewer than 100 depth pixels, an empty depth)
  // is not an error: it comes back skipped and changes nothing.
  FrameReport push(const Frame& frame);
  // Pushes frame i of a recording (any layout, processed frames included), with the recording's masks
  // when it has a mask folder, else the session's mask source. Errors name the file.
  FrameReport push(const Recording& recording, size_t i);

  // The current instances, in descending score (ties: smaller id first).
  std::vector<Instance> instances() const;
  // The map points and each point's instance.
  SceneMap scene() const;
  // Writes what `esam run` writes into `out_dir` (created if missing): points.bin, instance_points.bin,
  // instances.json, instances.ply, render.png, summary.json. Files are staged and renamed at the end, so a
  // failure leaves an earlier run's files whole. Throws esam::Error when nothing was merged yet or on a
  // write error.
  void write(const std::string& out_dir) const;

  // Forgets the scene and the network's memory (a new sequence).
  void reset();
  // Switches to the learned network with these weights (and the learned merging rule unless the
  // configuration asked for "geometric"), opening the best device if the session has none, and starts a
  // new sequence. Throws esam::Error as the constructor does; on an error the session is unchanged.
  void load_weights(const std::string& path);

  size_t frames_pushed() const;
  size_t frames_merged() const;
  std::string segmenter() const;     // "learned (esam-e, PATH)" or "geometric (superpoints as instances)"
  std::string mask_source() const;   // the source used for frames without masks
  std::string device_name() const;   // "" when no device was needed

 private:
  struct Impl;
  static std::unique_ptr<Impl> make_impl(const SessionConfig& config, std::optional<Device> device);
  std::unique_ptr<Impl> impl_;
};

}  // namespace esam
