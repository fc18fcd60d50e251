#pragma once
// `esam run --dump DIR`: per frame, what went into and came out of the frame segmenter, as raw
// little-endian arrays (the run-directory convention: no header) with their shapes in meta.json, under
// DIR/frame_NNNN/: points.bin (f32 N×6: x y z, r g b 0–255), superpoints.bin (i32 N), inst_masks.bin
// (u8 K×N), inst_scores.bin (f32 K), inst_labels.bin (i32 K), inst_boxes.bin (f32 K×6 corners),
// inst_merge_feats.bin (f32 K×D, when the segmenter has merge features). The network's internal stages
// are the model's own dump.
#include <string>

#include "esam/model/frame_io.h"
#include "pipeline/frame_input.h"

namespace esam::session {

void dump_frame(const std::string& dir, const pipeline::PreparedFrame& frame, const model::FrameInstances& instances);

}  // namespace esam::session
