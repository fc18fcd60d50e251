#pragma once
// A frame's network input as the stage dumps and the PyTorch reference store it: DIR/input_points.npy
// (f32 N×6: x y z metres, normalised r g b) and DIR/input_superpoints.npy (i32 N).
#include <string>

#include "esam/model/frame_io.h"

namespace esam::model {

void write_frame_input(const std::string& dir, const FrameInput& frame);
// num_superpoints = 1 + the largest id; frame_index stays 0. Throws esam::Error naming the file on a
// missing file or mismatched sizes.
FrameInput read_frame_input(const std::string& dir);

}  // namespace esam::model
