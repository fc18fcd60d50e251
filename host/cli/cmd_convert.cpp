// esam convert: a posed RGB-D recording → ESAM's processed layout (io/processed_writer.h), the frames
// exactly as `esam run` would prepare them and, for an `esam synth` scene, its ground truth as a
// reconstructed scene, so that converted recordings form a split ESAM-style tools read.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <set>

#include "cli/commands.h"
#include "esam/error.h"
#include "eval/scannet_labels.h"
#include "io/processed_writer.h"
#include "io/sequence.h"
#include "pipeline/frame_input.h"
#include "pipeline/mask_source.h"
#include "session/progress.h"
#include "session/run_recording.h"

namespace fs = std::filesystem;

namespace esam::cli {

namespace {

struct ConvertArgs {
  std::string input, to, out, scene, masks = "auto", format, intrinsics;
  size_t points = 20000, every = 1, max_frames = 0;
  uint64_t seed = 0;
  double depth_scale = 0, max_depth = 0;
  bool force = false;
};

// Converting processed data again would only copy it; say what it is instead.
void refuse_processed_input(const ConvertArgs& a) {
  require(a.format != "processed", "--format", "processed input is already in the layout convert writes");
  const fs::path in(a.input);
  if (fs::is_directory(in / "points") && fs::is_directory(in / "super_points"))
    fail(a.input,
         "is already in ESAM's processed layout (points/ and super_points/): nothing to convert; run it "
         "directly or copy its folders into the split");
}

io::Sequence open_input(const ConvertArgs& a, bool has_depth_scale, bool has_max_depth) {
  require(fs::is_directory(a.input), a.input.c_str(), "no such folder");
  refuse_processed_input(a);
  io::SequenceOptions so;
  so.format = a.format;
  so.every = a.every;
  so.max_frames = a.max_frames;
  if (has_depth_scale) so.depth_scale = a.depth_scale;
  if (has_max_depth) so.max_depth = a.max_depth;
  if (!a.intrinsics.empty()) so.intrinsics = session::parse_intrinsics(a.intrinsics);
  io::Sequence seq = io::open_sequence(a.input, so);
  require(seq.format != "processed", a.input.c_str(), "is already in ESAM's processed layout: nothing to convert");
  return seq;
}

// The destination must not overlap the input (ROOT/points + ROOT/super_points would turn the recording
// into a processed one), nor be a single processed recording, nor hold the scene already (unless --force).
void prepare_destination(const ConvertArgs& a, const io::ProcessedScenePaths& paths) {
  std::error_code ec;
  if (fs::exists(a.out) && fs::equivalent(a.out, a.input, ec))
    fail("--out", a.out + " is the input recording itself; write the processed split to another folder");
  const fs::path points = fs::path(a.out) / "points";
  if (fs::is_directory(points))
    for (const auto& e : fs::directory_iterator(points)) {
      const std::string stem = e.path().stem().string();
      if (e.is_regular_file() && e.path().extension() == ".bin" && !stem.empty() &&
          stem.find_first_not_of("0123456789") == std::string::npos)
        fail(a.out,
             "is one processed recording (" + e.path().string() + "), not a split of scenes: choose another --out");
    }
  const std::vector<std::string> existing = io::existing_scene_entries(paths);
  if (existing.empty()) return;
  if (!a.force)
    fail(existing.front(), "already exists and is not empty: scene '" + paths.scene + "' was converted into " + a.out +
                               " before; pass --force to replace it or --scene NAME to add it under another name");
  io::remove_scene_entries(paths);
}

// ScanNet200's thing ids (its labelled ids minus wall and floor), ascending: the stand-ins of synthetic thing classes.
std::vector<int64_t> scannet200_thing_ids() {
  const eval::ScanNetLabels labels = eval::scannet_labels("scannet200");
  std::vector<int64_t> out;
  for (int64_t id : labels.valid_ids)
    if (std::find(labels.stuff_ids.begin(), labels.stuff_ids.end(), id) == labels.stuff_ids.end()) out.push_back(id);
  return out;
}

std::unique_ptr<pipeline::MaskSource> open_masks(const std::string& spec, const io::Sequence& seq) {
  require(spec != "sam", "--masks",
          "convert runs on the CPU and does not run SAM: pass a mask folder (e.g. the SAM masks `esam sam INPUT --out "
          "DIR` writes) or segmenter");
  return pipeline::open_mask_source(spec, seq);
}

io::ProcessedFrame processed_frame(const pipeline::PreparedFrame& f) {
  io::ProcessedFrame out;
  out.points.xyz = f.input.xyz;  // world frame: backprojected through the frame's camera-to-world pose
  out.points.rgb = f.rgb255;
  out.superpoints.assign(f.input.superpoints.begin(), f.input.superpoints.end());
  return out;
}

// Processed frames are read as numbered files (points/<scene>/<integer>.bin, in integer order), so the
// frames keep their names only when those are distinct integers; otherwise (TUM timestamps) they are
// numbered by their position in the recording.
bool names_are_frame_numbers(const io::Sequence& seq) {
  std::set<unsigned long long> seen;
  for (const io::FrameFiles& f : seq.frames) {
    if (f.name.empty() || f.name.size() > 18 || f.name.find_first_not_of("0123456789") != std::string::npos)
      return false;
    if (!seen.insert(std::stoull(f.name)).second) return false;
  }
  return true;
}

// Every frame through the same preparation as `esam run`; returns the frames written.
size_t convert_frames(const io::Sequence& seq, pipeline::MaskSource& masks, const ConvertArgs& a,
                      const io::ProcessedScenePaths& paths) {
  const bool keep_names = names_are_frame_numbers(seq);
  if (!keep_names)
    std::fprintf(stderr,
                 "esam convert: frame names are not distinct integers (e.g. '%s'): frames are written as 0..%zu in "
                 "recording order\n",
                 seq.frames.front().name.c_str(), seq.frames.size() - 1);
  pipeline::FrameOptions fo;
  fo.num_points = a.points;
  fo.seed = a.seed;
  session::Progress progress(seq.frames.size());
  size_t written = 0;
  std::string last_notice;
  for (size_t i = 0; i < seq.frames.size(); ++i) {
    const pipeline::PreparedFrame f = pipeline::prepare_sequence_frame(seq, i, masks, fo);
    if (!f.notice.empty() && f.notice != last_notice)
      progress.message("esam convert: frame " + f.name + ": " + f.notice);
    if (!f.notice.empty()) last_notice = f.notice;
    if (f.skipped) {
      progress.message("esam convert: warning: frame " + f.name + " skipped (not written): " + f.skip_reason);
      progress.update(i + 1, f.name + ": skipped");
      continue;
    }
    io::write_processed_frame(io::processed_frame_files(paths, keep_names ? f.name : std::to_string(i)),
                              processed_frame(f));
    ++written;
    progress.update(i + 1, f.name + ": " + std::to_string(f.input.num_points()) + " points, " +
                               std::to_string(f.input.num_superpoints) + " superpoints");
  }
  progress.finish();
  return written;
}

void print_classes(const io::ProcessedSceneGt& gt) {
  std::printf("esam convert: stand-in ScanNet200 ids (distinct per class, not the real categories):");
  for (const io::StandInClass& c : gt.classes)
    std::printf(" %s %lld→%lld", c.name.c_str(), (long long)c.synthetic_id, (long long)c.scannet_id);
  std::printf("\n");
}

int run_convert(const ConvertArgs& a, bool has_depth_scale, bool has_max_depth) {
  require(a.to == "processed", "--to", "unknown target '" + a.to + "' (known: processed)");
  require(a.points >= 1, "--points", "must be at least 1");
  require(a.every >= 1, "--every", "must be at least 1");
  const io::Sequence seq = open_input(a, has_depth_scale, has_max_depth);
  for (const auto& w : seq.warnings) std::fprintf(stderr, "esam convert: warning: %s\n", w.c_str());
  const io::ProcessedScenePaths paths = io::processed_scene_paths(a.out, a.scene.empty() ? seq.scene : a.scene);
  const fs::path gt_dir = fs::path(seq.dir) / "gt";
  // Ground truth is read (and checked) before anything is written.
  std::optional<io::ProcessedSceneGt> gt;
  if (fs::is_directory(gt_dir)) gt = io::convert_synthetic_gt(gt_dir.string(), scannet200_thing_ids());
  std::unique_ptr<pipeline::MaskSource> masks = open_masks(a.masks, seq);
  prepare_destination(a, paths);

  std::fprintf(stderr, "esam convert: %s (%s layout, %zu frames), masks: %s, %zu points, seed %llu → scene %s of %s\n",
               seq.dir.c_str(), seq.format.c_str(), seq.frames.size(), masks->name().c_str(), a.points,
               (unsigned long long)a.seed, paths.scene.c_str(), a.out.c_str());
  // A conversion that fails part-way (an unreadable image, say) leaves no half-written scene behind.
  size_t written = 0;
  try {
    written = convert_frames(seq, *masks, a, paths);
  } catch (...) {
    io::remove_scene_entries(paths);
    throw;
  }
  if (written == 0) {
    io::remove_scene_entries(paths);
    fail(seq.dir, "no frame could be converted: all " + std::to_string(seq.frames.size()) + " frames were skipped");
  }
  std::printf("esam convert: wrote %zu of %zu frames to %s/ and %s/\n", written, seq.frames.size(),
              paths.frame_points.c_str(), paths.frame_super_points.c_str());
  if (gt) {
    io::write_processed_scene_gt(paths, *gt);
    print_classes(*gt);
    std::printf("esam convert: ground truth: %zu vertices, %zu objects → %s, %s, %s, %s\n", gt->num_vertices,
                gt->num_objects, paths.points.c_str(), paths.instance_mask.c_str(), paths.semantic_mask.c_str(),
                paths.segments.c_str());
  } else {
    std::printf("esam convert: no ground truth (%s/ absent): the scene can be run but not evaluated\n", gt_dir.c_str());
  }
  return 0;
}

const Command convert_command(40, [](CLI::App& app) -> Command::Run {
  auto a = std::make_shared<ConvertArgs>();
  auto* sub =
      app.add_subcommand("convert", "Write a posed RGB-D recording in ESAM's processed layout (one scene of a split)");
  sub->add_option("input", a->input,
                  "Recording folder (esam, redwood or tum layout; an esam synth scene also gives its ground truth)")
      ->required();
  sub->add_option("--to", a->to,
                  "Target layout: processed (ESAM's points/<scene>/, super_points/<scene>/ and, for synth scenes, the "
                  "reconstructed-scene ground truth)")
      ->required();
  sub->add_option("--out", a->out,
                  "Split folder ROOT to write the scene into (created if needed; other scenes are kept)")
      ->required();
  sub->add_option("--scene", a->scene, "Scene name in the split (default: the input folder's name)");
  sub->add_option("--masks", a->masks,
                  "2D masks for the superpoints: auto (INPUT/masks if it holds masks, else segmenter), segmenter, or a "
                  "mask folder");
  sub->add_option("--points", a->points, "Points sampled per frame (ESAM: 20000); as esam run --points");
  sub->add_option("--seed", a->seed, "Run seed (point sampling, k-means); as esam run --seed");
  sub->add_option("--every", a->every, "Use every N-th frame");
  sub->add_option("--max-frames", a->max_frames, "Use at most N frames (0 = all)");
  sub->add_option("--format", a->format, "Recording layout: esam, redwood, tum (default: detect)");
  sub->add_option("--intrinsics", a->intrinsics, "fx,fy,cx,cy (overrides the recording's)");
  auto* ds = sub->add_option("--depth-scale", a->depth_scale, "Metres per depth unit (default 0.001; TUM 0.0002)");
  auto* md = sub->add_option("--max-depth", a->max_depth, "Drop depth beyond M metres");
  sub->add_flag("--force", a->force, "Replace the scene when ROOT already holds it");
  return [a, ds, md] { return run_convert(*a, ds->count() > 0, md->count() > 0); };
});

}  // namespace

}  // namespace esam::cli
