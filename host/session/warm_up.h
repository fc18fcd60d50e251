#pragma once
// A synthetic room-sized frame for warming the network up before the stream starts: running it once
// makes the driver build (and, on CPU drivers, JIT) the pipelines a real frame of that size uses, so the
// first real frame does not pay for them.
#include <cstddef>
#include <cstdint>

#include "esam/model/frame_io.h"

namespace esam::session {

// num_points points on a 4 × 4 m floor, two walls and a few boxes, shifted by `shift` metres along x;
// random normalised colours; superpoints = occupied 0.5 m grid cells (ids contiguous). Deterministic.
model::FrameInput synthetic_room_frame(size_t num_points, uint64_t seed, float shift);

}  // namespace esam::session
