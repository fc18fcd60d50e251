#pragma once
// `esam run --dump DIR`: per frame, what went into and came out of the frame segmenter as NumPy files
// under DIR/frame_NNNN/ (NNNN = position in the stream), with the names of the model's stage dumps and of
// the PyTorch reference (tools/reference/run_reference.py reads input_points / input_superpoints):
// input_points (f32 N×6: x y z metres, normalised r g b — the network's input), input_superpoints (i32 N),
// colors (u8 N×3, 0–255), inst_masks (u8 K×N), inst_scores (f32 K), inst_labels (i32 K), inst_boxes
// (f32 K×6 corners), inst_merge_feats (f32 K×D, when the segmenter has merge features), pixels (i32 N,
// v · width + u of each point's pixel, RGB-D frames only), gt_instance / gt_semantic (i32 N, when the
// recording has per-point ground truth: processed GT folders or esam synth's per-pixel images) and meta.json (frame
// name, skipped or not, and width / height with pixels). With --weights the network adds its stage dumps to the same
// folders.
#include <string>

#include "esam/model/frame_io.h"
#include "pipeline/frame_input.h"

namespace esam::session {

void dump_frame(const std::string& dir, const pipeline::PreparedFrame& frame, const model::FrameInstances& instances);

}  // namespace esam::session
