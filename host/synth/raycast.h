#pragma once
// CPU ray caster over the analytic scene: per pixel the nearest surface (camera-z depth, part,
// incidence) and its shaded colour. Culling is per object AABB (then per part); rows are split over
// OpenMP threads, and every pixel depends only on its own ray, so output is identical for any thread count.
#include <vector>

#include "io/rgbd.h"
#include "synth/scene.h"

namespace esam::synth {

struct RenderedFrame {
  int width = 0, height = 0;
  std::vector<float> depth;          // camera z in metres; 0 where nothing is hit
  std::vector<int> part;             // index into Scene::parts; -1 where nothing is hit
  std::vector<float> cos_incidence;  // |cos| of the angle between the ray and the surface normal
  std::vector<float> rgb;            // shaded colour 0–1, 3 per pixel
};

// Pixel (u, v) looks along R · ((u − cx)/fx, (v − cy)/fy, 1): integer pixel coordinates, as
// io::backproject uses them, so back-projecting the depth lands on the surface.
RenderedFrame render(const Scene& scene, const CameraPose& pose, const io::Intrinsics& K, int width, int height);

// The nearest hit of one ray (t_max bounds the search); part = -1 when none. Exposed for tests.
struct RayHit {
  double t = 0;
  int part = -1;
  Vec3 normal;
};
RayHit cast_ray(const Scene& scene, Vec3 origin, Vec3 dir, double t_max = 1e30);

}  // namespace esam::synth
