#include "session/online_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "session/process_memory.h"

namespace esam::session {

namespace {

merge::MergerOptions merger_options(const SessionOptions& o) {
  merge::MergerOptions m;
  m.rule = o.merge;
  m.view_cap = o.view_cap;
  m.min_overlap = o.min_overlap;
  m.overlap_cell = o.overlap_cell;
  m.class_aware = o.class_aware;
  m.use_box = o.use_box;
  m.use_feature = o.use_feature;
  m.score_support = o.score_support;
  m.merge_threshold = o.merge_threshold;
  m.mask_vote = o.mask_vote;
  return m;
}

class StageClock {
 public:
  explicit StageClock(std::vector<StageTime>& out) : out_(out), t_(std::chrono::steady_clock::now()) {}
  void lap(const char* stage) {
    const auto now = std::chrono::steady_clock::now();
    out_.push_back({stage, std::chrono::duration<double, std::milli>(now - t_).count()});
    t_ = now;
  }

 private:
  std::vector<StageTime>& out_;
  std::chrono::steady_clock::time_point t_;
};

}  // namespace

OnlineSession::OnlineSession(gpu::Context* ctx, const SessionOptions& options,
                             std::unique_ptr<FrameSegmenter> segmenter)
    : ctx_(ctx),
      options_(options),
      segmenter_(std::move(segmenter)),
      map_(options.voxel_size),
      merger_(merger_options(options), ctx) {
  require(segmenter_ != nullptr, "Session", "no frame segmenter given");
  if (ctx_)
    pipelines_seen_ = ctx_->pipeline_count();  // what a warm-up built before the session is not the first frame's
}

OnlineSession::~OnlineSession() = default;

void OnlineSession::reset() {
  map_ = merge::VoxelMap(options_.voxel_size);
  merger_.clear();
  segmenter_->reset();
  pending_camera_.reset();
  last_camera_.reset();
  up_sum_ = position_sum_ = {0, 0, 0};
  cameras_ = pushed_ = merged_ = 0;
  last_instances_ = {};
}

void OnlineSession::set_camera(const output::Camera& camera) { pending_camera_ = camera; }

FrameResult OnlineSession::push(const pipeline::PreparedFrame& frame, std::vector<StageTime> prepare_stages) {
  FrameResult r;
  r.index = frame.index;
  r.name = frame.name;
  r.masks = frame.num_masks;
  r.stages = std::move(prepare_stages);
  ++pushed_;
  // Memory after the frame, and the pipelines created for it (its preparation included): after the
  // warm-up there should be none.
  auto record_counters = [&] {
    r.host_rss_bytes = resident_set_bytes();
    r.state_bytes = memory_bytes();
    if (!ctx_) return;
    r.device_bytes = ctx_->device_bytes_allocated();
    r.new_pipelines = ctx_->pipeline_count() - std::min(pipelines_seen_, ctx_->pipeline_count());
    const auto& keys = ctx_->pipeline_keys();
    r.new_pipeline_keys.assign(keys.end() - std::ptrdiff_t(std::min(r.new_pipelines, keys.size())), keys.end());
    pipelines_seen_ = ctx_->pipeline_count();
  };
  const std::optional<output::Camera> camera = std::move(pending_camera_);
  pending_camera_.reset();
  if (frame.skipped) {
    last_instances_ = {};
    r.skipped = true;
    r.skip_reason = frame.skip_reason;
    r.merge.total = merger_.instances().size();
    r.map_points = map_.size();
    for (auto& s : r.stages) r.total_ms += s.ms;
    record_counters();
    return r;
  }
  const auto& in = frame.input;
  r.points = in.num_points();
  r.superpoints = size_t(in.num_superpoints);
  require(frame.rgb255.size() == in.xyz.size(), "OnlineSession::push", "frame colours do not match its points");

  StageClock clock(r.stages);
  last_instances_ = segmenter_->segment(in);
  clock.lap("segment");
  // A segmenter that times its own stages (the learned model) replaces "segment" by them.
  if (auto sub = segmenter_->last_stage_times(); !sub.empty()) {
    const double segment_ms = r.stages.back().ms;
    r.stages.pop_back();
    double sum = 0;
    for (auto& [name, ms] : sub) {
      r.stages.push_back({"model " + name, ms});
      sum += ms;
    }
    r.stages.push_back({"model other", std::max(0.0, segment_ms - sum)});
  }
  const std::vector<uint32_t> voxels = map_.insert(in.xyz.data(), frame.rgb255.data(), in.num_points());
  clock.lap("map");
  std::vector<uint64_t> cells;
  if (options_.merge == merge::MergeRule::geometric) {
    cells.resize(voxels.size());
    for (size_t i = 0; i < voxels.size(); ++i) cells[i] = map_.cell_key(voxels[i], options_.overlap_cell);
  }
  r.merge = merger_.merge(last_instances_, voxels, uint32_t(frame.index), cells);
  clock.lap("merge");
  ++merged_;
  r.map_points = map_.size();
  if (camera) {
    last_camera_ = camera;
    for (int a = 0; a < 3; ++a)
      up_sum_[size_t(a)] -= camera->pose[size_t(4 * a + 1)],
          position_sum_[size_t(a)] += camera->pose[size_t(4 * a + 3)];
    ++cameras_;
  }
  for (auto& s : r.stages) r.total_ms += s.ms;
  record_counters();
  return r;
}

FrameResult OnlineSession::push_rgbd(const io::RgbdImages& images, const io::Intrinsics& K, const io::Pose& pose,
                                     double depth_scale, double max_depth, const pipeline::MaskSet& masks,
                                     std::vector<StageTime> earlier_stages, const std::string& name) {
  std::vector<StageTime> stages = std::move(earlier_stages);
  StageClock clock(stages);
  pipeline::PreparedFrame frame =
      pipeline::prepare_rgbd_frame(images, K, pose, depth_scale, max_depth, masks, options_.frame, pushed_);
  frame.name = name.empty() ? std::to_string(pushed_) : name;
  clock.lap("prepare");
  set_camera({pose, K, images.width, images.height});
  return push(frame, std::move(stages));
}

std::vector<output::SceneInstance> OnlineSession::instances() const {
  const auto& state = merger_.instances();
  std::vector<output::SceneInstance> out;
  for (uint32_t id : merger_.view()) {
    const auto& m = state[id];
    output::SceneInstance s;
    s.id = id;
    s.model_order = uint32_t(out.size());  // position in the view: the model's output order
    s.score = merger_.reported_score(m);
    s.label = m.label;
    s.points = merger_.mask(m);
    s.box = m.box;
    s.first_frame = m.first_frame;
    s.last_frame = m.last_frame;
    s.aabb = {INFINITY, INFINITY, INFINITY, -INFINITY, -INFINITY, -INFINITY};
    for (uint32_t v : s.points) {
      const auto p = map_.position(v);
      for (int a = 0; a < 3; ++a)
        s.aabb[size_t(a)] = std::min(s.aabb[size_t(a)], p[size_t(a)]),
        s.aabb[size_t(a) + 3] = std::max(s.aabb[size_t(a) + 3], p[size_t(a)]);
    }
    if (s.points.empty()) s.aabb = m.box;
    out.push_back(std::move(s));
  }
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.score > b.score || (a.score == b.score && a.id < b.id);
  });
  return out;
}

output::Scene OnlineSession::scene() const {
  output::Scene s;
  s.points.resize(6 * map_.size());
  for (uint32_t v = 0; v < map_.size(); ++v) {
    const auto p = map_.position(v), c = map_.color(v);
    std::copy(p.begin(), p.end(), &s.points[6 * size_t(v)]);
    std::copy(c.begin(), c.end(), &s.points[6 * size_t(v) + 3]);
  }
  s.instances = instances();
  s.last_camera = last_camera_;
  const double n = std::sqrt(up_sum_[0] * up_sum_[0] + up_sum_[1] * up_sum_[1] + up_sum_[2] * up_sum_[2]);
  if (cameras_ > 0 && n > 1e-9 * double(cameras_)) {
    s.up = std::array<double, 3>{up_sum_[0] / n, up_sum_[1] / n, up_sum_[2] / n};
    const auto& u = *s.up;
    const double height =
        (position_sum_[0] * u[0] + position_sum_[1] * u[1] + position_sum_[2] * u[2]) / double(cameras_);
    s.top_cut = height + 0.5;  // above the mean camera height + 0.5 m: the ceiling, left out of the top view
  }
  return s;
}

}  // namespace esam::session
