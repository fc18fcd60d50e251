// esam run: online 3D instance segmentation of a posed RGB-D recording (host/session/run_recording.h).
#include <memory>

#include "cli/commands.h"
#include "cli/sam_options.h"
#include "esam/error.h"
#include "session/run_recording.h"
#include "session/run_split.h"

namespace esam::cli {

namespace {

struct RunArgs {
  session::RunOptions o;
  session::SplitOptions split;
  SamCliOptions sam;
  std::string intrinsics;
  double depth_scale = 0, max_depth = 0;
  bool no_warm_up = false, no_overlap = false;
};

const Command run_command(20, [](CLI::App& app) -> Command::Run {
  auto a = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand("run", "Segment a posed RGB-D recording into 3D instances, frame by frame");
  sub->add_option("input", a->o.input,
                  "Recording folder (esam, redwood, tum or processed layout), or a split of scenes with --scenes")
      ->required();
  sub->add_option("--out", a->o.out_dir, "Output folder (created if needed); with --scenes, one OUT/<scene>/ per scene")
      ->required();
  auto* scenes = sub->add_option("--scenes", a->split.scenes,
                                 "INPUT is a split (ESAM's processed points/<scene>/ layout or a folder of "
                                 "recordings): run these scenes, comma-separated, or all");
  sub->add_option("--shard", a->split.shard,
                  "With --scenes: run every N-th chosen scene starting at the K-th (K/N, K from 0), for a job array");
  sub->add_flag("--force", a->split.force,
                "With --scenes: run scenes whose run folder is already complete again (default: skip them)");
  sub->add_option("--weights", a->o.weights,
                  "Network weights (safetensors with official keys): segment with the learned ESAM model and merge "
                  "with its learned rule");
  sub->add_option(
      "--masks", a->o.masks,
      "2D masks: auto (DIR/masks if present, else SAM if installed, else segmenter), sam, segmenter, or a mask folder");
  a->sam.add_to(*sub);
  sub->add_option("--format", a->o.format, "Recording layout: esam, redwood, tum, processed (default: detect)");
  sub->add_option("--merge", a->o.merge, "Merging: learned (needs --weights) or geometric (default without weights)");
  sub->add_option(
      "--merge-terms", a->o.merge_terms,
      "Factors of the learned similarity F·f × IoU: box,feature (default), or box / feature alone (ablations)");
  sub->add_option("--score-support", a->o.score_support,
                  "ESAM-VK extension: report each instance's score times n/(n+K), n = observations merged into it, so "
                  "once-seen fragments rank low (default 0: ESAM's running-mean score)");
  sub->add_option("--merge-threshold", a->o.merge_threshold,
                  "ESAM-VK extension: merge a stored and a new instance only when their similarity C exceeds T, for "
                  "either rule (default 0: ESAM's C > 0)");
  sub->add_option(
      "--mask-vote", a->o.mask_vote,
      "ESAM-VK extension: report a voxel in an instance's mask only if at least this fraction of the instance's "
      "observations that sampled it had it in their mask (default 0: ESAM's union of all merged masks)");
  sub->add_option("--device", a->o.device, "Vulkan device index or name (learned path)");
  sub->add_option("--seed", a->o.seed, "Run seed (point sampling, k-means)");
  sub->add_option("--every", a->o.every, "Use every N-th frame");
  sub->add_option("--max-frames", a->o.max_frames, "Use at most N frames (0 = all)");
  auto* ds = sub->add_option("--depth-scale", a->depth_scale, "Metres per depth unit (default 0.001; TUM 0.0002)");
  sub->add_option("--intrinsics", a->intrinsics, "fx,fy,cx,cy (overrides the recording's)");
  auto* md = sub->add_option("--max-depth", a->max_depth, "Drop depth beyond M metres");
  sub->add_option("--points", a->o.points, "Points sampled per frame (ESAM: 20000)");
  sub->add_flag("--no-warm-up", a->no_warm_up,
                "Do not run the network once on a synthetic frame before the first real one (the first frame then pays "
                "for building the pipelines)");
  sub->add_option("--max-state-gib", a->o.max_state_gib,
                  "Stop (writing a partial result) when the scene's map and instances exceed this many GiB (default: "
                  "half of this machine's memory)");
  sub->add_flag("--pin-driver-threads", a->o.pin_driver_threads,
                "CPU Vulkan drivers (lavapipe): pin the driver's compute threads to distinct CPUs, for steadier frame "
                "times (off by default: it moves threads of the process)");
  sub->add_flag("--no-overlap", a->no_overlap,
                "Prepare each frame only when its turn comes (default: frame t+1's images, 2D masks and superpoints "
                "are prepared on a second thread while frame t is on the device; the results are the same)");
  sub->add_option(
      "--dump", a->o.dump_dir,
      "Write each frame's inputs, instances and (with --weights) every network stage as .npy under DIR/frame_NNNN/");
  return [a, ds, md, scenes] {
    a->o.warm_up = !a->no_warm_up;
    a->o.overlap = !a->no_overlap;
    if (ds->count()) a->o.depth_scale = a->depth_scale;
    if (md->count()) a->o.max_depth = a->max_depth;
    if (!a->intrinsics.empty()) a->o.intrinsics = session::parse_intrinsics(a->intrinsics);
    a->o.sam = a->sam.resolve();
    a->o.sam_weights = a->sam.weights;
    if (scenes->count()) return session::run_split(a->o, a->split);
    require(a->split.shard.empty() && !a->split.force, "--shard/--force",
            "apply to a split: add --scenes all (or a list)");
    return session::run_recording(a->o);
  };
});

}  // namespace

}  // namespace esam::cli
