#pragma once
// The online session (docs/inference.md §8): frames go in one at a time, each is turned into points and
// superpoints, segmented into 3-D instances (the learned model or the geometric baseline), mapped onto
// the global 2 cm voxel map and merged into the scene's instances. `esam run` is a thin loop over it.
//
//   OnlineSession s(&ctx, options, std::make_unique<GeometricSegmenter>());
//   for (...) { auto r = s.push_rgbd(images, K, pose, depth_scale, max_depth, masks); ... }
//   auto scene = s.scene();   // map points + the returned instances (output/scene.h)
//
// Internal to the library: the public API (esam/session.h) wraps it.
#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "merge/online_merger.h"
#include "merge/voxel_map.h"
#include "output/scene.h"
#include "pipeline/frame_input.h"
#include "session/segmenter.h"

namespace esam::gpu {
class Context;
}

namespace esam::session {

struct SessionOptions {
  merge::MergeRule merge = merge::MergeRule::geometric;
  size_t view_cap = 100;                    // inscat_topk_insts (docs/inference.md §1; 200 in the stream config)
  double min_overlap = 0.25;                // geometric rule (merge/similarity_rules.h)
  int overlap_cell = 4;                     // geometric rule: overlap measured on cells of 4³ map voxels
  bool class_aware = false;                 // label gating of the learned rule
  bool use_box = true, use_feature = true;  // the learned rule's two factors (ablations switch one off)
  double score_support = 0;                 // ESAM-VK extension (merge/online_merger.h): 0 = ESAM's running-mean score
  double merge_threshold = 0;               // ESAM-VK extension (merge/online_merger.h): 0 = ESAM's C > 0
  double mask_vote = 0;                     // ESAM-VK extension (merge/online_merger.h): 0 = ESAM's mask union
  float voxel_size = 0.02f;                 // scene map grid
  pipeline::FrameOptions frame;             // points per frame, run seed, superpoint settings
};

struct StageTime {
  std::string stage;
  double ms = 0;
};

struct FrameResult {
  size_t index = 0;  // position in the stream (as pushed / in the sequence)
  std::string name;
  bool skipped = false;
  std::string skip_reason;
  size_t points = 0, superpoints = 0, masks = 0;
  merge::MergeStats merge;   // frame instances, matched, added, total stored
  size_t new_pipelines = 0;  // compute pipelines the device created since the previous push (or the session's start)
  std::vector<std::string> new_pipeline_keys;  // which ones (Context::pipeline_keys)
  size_t map_points = 0;                       // occupied voxels after this frame
  // Memory after this frame: the process's resident bytes, the device memory the context holds (0 without
  // a device), and the map's and the merger's own bytes (what grows with the scene).
  uint64_t host_rss_bytes = 0, device_bytes = 0, state_bytes = 0;
  std::vector<StageTime> stages;  // this frame's wall time per stage
  double total_ms = 0;            // the sum of `stages`: the frame's time on the pushing thread
  // Host work for this frame that ran ahead on a background thread while the previous frame was pushed
  // (session/sequence_frames.h); not part of total_ms.
  std::vector<StageTime> ahead;
};

class OnlineSession {
 public:
  // ctx: the device (needed by the learned merging rule and the learned segmenter; may be null for the
  // geometric baseline). Throws esam::Error on inconsistent options.
  OnlineSession(gpu::Context* ctx, const SessionOptions& options, std::unique_ptr<FrameSegmenter> segmenter);
  ~OnlineSession();

  // A frame already turned into points and superpoints (pipeline/frame_input.h). `prepare_stages` are
  // the times its preparation took, reported first in the result. A skipped frame changes nothing.
  FrameResult push(const pipeline::PreparedFrame& frame, std::vector<StageTime> prepare_stages = {});
  // An RGB-D frame with its own camera (the stream use): prepared here, then pushed. `earlier_stages` (e.g.
  // the 2D masks) are reported before "prepare"; `name` "" = the frame's position in the stream.
  FrameResult push_rgbd(const io::RgbdImages& images, const io::Intrinsics& K, const io::Pose& pose, double depth_scale,
                        double max_depth, const pipeline::MaskSet& masks, std::vector<StageTime> earlier_stages = {},
                        const std::string& name = "");
  // Tells the session which camera saw the frame pushed next (for the render and the "up" estimate);
  // push_rgbd does it itself.
  void set_camera(const output::Camera& camera);

  // The returned view (docs/inference.md §7.4 step 10) as output instances, in descending score.
  std::vector<output::SceneInstance> instances() const;
  // Map points and instances, ready for the writers (output/).
  output::Scene scene() const;

  const merge::VoxelMap& map() const { return map_; }
  const merge::OnlineMerger& merger() const { return merger_; }
  const FrameSegmenter& segmenter() const { return *segmenter_; }
  // The segmenter's output for the last merged frame (for --dump).
  const model::FrameInstances& last_instances() const { return last_instances_; }
  size_t frames_pushed() const { return pushed_; }
  size_t frames_merged() const { return merged_; }
  // Bytes of the map and the merger state (what grows with the scene).
  size_t memory_bytes() const { return map_.memory_bytes() + merger_.memory_bytes(); }
  const SessionOptions& options() const { return options_; }

  // Forgets everything (a new sequence).
  void reset();

 private:
  gpu::Context* ctx_;
  SessionOptions options_;
  std::unique_ptr<FrameSegmenter> segmenter_;
  merge::VoxelMap map_;
  merge::OnlineMerger merger_;
  std::optional<output::Camera> pending_camera_, last_camera_;
  // Sums over the cameras of merged frames: image-up directions (−y axis) and positions, for the world
  // "up" and the top-down view's height cut (no per-frame storage).
  std::array<double, 3> up_sum_{0, 0, 0}, position_sum_{0, 0, 0};
  size_t cameras_ = 0;
  size_t pushed_ = 0, merged_ = 0;
  size_t pipelines_seen_ = 0;  // the device's pipeline count after the previous push
  model::FrameInstances last_instances_;
};

}  // namespace esam::session
