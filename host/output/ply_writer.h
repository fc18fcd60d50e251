#pragma once
// instances.ply: the scene map points coloured by instance, binary little-endian PLY with vertex
// properties x y z (float), red green blue (uchar), instance (int; −1 none) — opens in MeshLab,
// CloudCompare and Open3D. A point in several instances takes the best-scoring one (point_owner);
// points in none keep their own colour, dimmed to grey-ish so the instances stand out.
#include <string>

#include "output/scene.h"

namespace esam::output {

std::string ply_bytes(const Scene& scene);
void write_instances_ply(const std::string& path, const Scene& scene);

// The display colour of map point p given its owner (−1 = none), shared by the PLY and the render.
std::array<uint8_t, 3> display_color(const Scene& scene, size_t p, int32_t owner);

}  // namespace esam::output
