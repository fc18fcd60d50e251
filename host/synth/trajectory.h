#pragma once
// Camera trajectories through a scene (evaluation notes §5.2): a smooth Catmull-Rom path through
// viewpoints of the scene's objects at 1.2–1.6 m height — table seen past the lamp (occlusion), the shelf,
// a sweep along the sofa (never whole), the poster, the desk, and the table again (a revisit after the
// table has been out of view for most of the sequence). Frames are spaced evenly in eye travel plus
// view rotation; the fast preset samples the path unevenly with look-at jitter (larger, jerkier jumps).
// With `laps` > 1 the frames walk the path that many times, back and forth (a long stream that keeps
// revisiting the same room); laps = 1 is the single pass.
#include <cstdint>
#include <vector>

#include "synth/scene.h"

namespace esam::synth {

std::vector<CameraPose> make_trajectory(const Scene& scene, int frames, bool fast, uint64_t seed, int laps = 1);

// Input-pose noise: a random-walk drift reaching about `metres` in translation (and 1° per 2 cm in
// rotation about the camera centre) over the sequence. metres = 0 returns the poses unchanged.
std::vector<io::Pose> add_pose_noise(const std::vector<io::Pose>& poses, double metres, uint64_t seed);

}  // namespace esam::synth
