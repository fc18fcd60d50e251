#pragma once
// Writes a synthetic scene directory (docs/formats.md, "Synthetic scenes"; read by esam run and esam eval):
// color/ depth/ pose/ intrinsic.txt (the esam layout), masks/<preset>/<i>/<k>.png and gt/.
#include <functional>
#include <string>

#include "synth/options.h"

namespace esam::synth {

struct SynthSummary {
  int frames = 0, objects = 0;
  size_t vertices = 0, masks[3] = {0, 0, 0};  // per mask preset, in mask_preset_names() order
  double seconds = 0;
};

// Throws esam::Error when o.out exists and is not empty (unless o.force: then the generator's own
// entries — color, depth, pose, masks, gt, intrinsic.txt — are replaced) or on any failed write.
// `progress` gets one line per written frame; frames are written in parallel, so the lines come in
// completion order (one call at a time).
SynthSummary write_scene(const SynthOptions& o, const std::function<void(const std::string&)>& progress = {});

}  // namespace esam::synth
