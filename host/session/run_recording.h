#pragma once
// `esam run`: a recording on disk → a run directory (docs/formats.md: points.bin, instance_points.bin,
// instances.json, instances.ply, render.png, summary.json), with progress and a per-stage time table on stderr.
#include <optional>
#include <string>

#include "io/rgbd.h"
#include "sam/sam_auto_masks.h"

namespace esam::session {

struct RunOptions {
  std::string input, out_dir;
  std::string scene;    // one scene of the split at `input` ("" = input is one recording)
  std::string weights;  // learned model weights; "" = the geometric baseline
  // auto | segmenter | sam | a mask folder (pipeline/mask_source.h). auto: the recording's masks/ folder,
  // else SAM when its weights are installed, else the segmenter.
  std::string masks = "auto";
  std::string sam_weights;                  // SAM weights for --masks sam / auto ("" = sam::default_sam_weights())
  sam::SamAutoOptions sam;                  // SAM's prompts, policy and thresholds
  std::string format;                       // "" = detect
  std::string merge;                        // "" = learned with weights, geometric without
  std::string merge_terms = "box,feature";  // the learned rule's factors (ablations: "box" or "feature")
  double score_support = 0;                 // reported score × n / (n + K), n = merged observations (0: ESAM's score)
  double merge_threshold = 0;               // pairs merge only when C > T (0: ESAM's rule)
  double mask_vote = 0;  // voxels kept in ≥ this fraction of the observations that saw them (0: union)
  std::string device;    // Vulkan device index or name ("" = ESAM_DEVICE or the best)
  uint64_t seed = 0;
  size_t every = 1, max_frames = 0, points = 20000;
  std::optional<double> depth_scale, max_depth;
  std::optional<io::Intrinsics> intrinsics;
  std::string dump_dir;
  bool warm_up = true;  // run the network once on a synthetic frame before the first real one
  // The scene's state (map + merger) may grow to this many GiB; beyond, the run stops and writes what it
  // has as a partial result (0 = half of the machine's memory).
  double max_state_gib = 0;
  bool overlap = true;
  bool pin_driver_threads = false;  // CPU drivers: pin the driver's compute workers (steadier frame times) // prepare
                                    // frame t+1 on the host while frame t is on the device (sequence_frames.h)
};

// Runs the whole recording; returns the exit code (0) and, when frames_run is given, the frames it ran. Bad input
// throws esam::Error naming the file (the tool prints it and exits non-zero); a recording whose every frame had to be
// skipped is an error.
int run_recording(const RunOptions& options, size_t* frames_run = nullptr);

// Half of this machine's physical memory, in GiB (the default --max-state-gib).
double default_max_state_gib();

// "fx,fy,cx,cy" → intrinsics; throws esam::Error naming --intrinsics on anything else.
io::Intrinsics parse_intrinsics(const std::string& text);

}  // namespace esam::session
