#include "synth/raycast.h"

#include <cmath>

namespace esam::synth {

namespace {

// Culling groups: one per object (its parts' union box) and one per stuff part.
struct Group {
  Aabb box;
  std::vector<int> parts;
};

std::vector<Group> make_groups(const Scene& scene) {
  std::vector<Group> groups;
  for (const auto& o : scene.objects) groups.push_back({o.aabb, o.parts});
  for (size_t i = 0; i < scene.parts.size(); ++i)
    if (scene.parts[i].object < 0) groups.push_back({bounds(scene.parts[i].prim), {int(i)}});
  return groups;
}

RayHit cast(const Scene& scene, const std::vector<Group>& groups, Vec3 o, Vec3 d, double t_max) {
  const Vec3 inv{1.0 / d.x, 1.0 / d.y, 1.0 / d.z};
  constexpr double t_min = 1e-6;
  RayHit best;
  best.t = t_max;
  for (const auto& g : groups) {
    if (!ray_hits_aabb(g.box, o, inv, t_min, best.t)) continue;
    for (int pi : g.parts) {
      Hit h;
      if (intersect(scene.parts[pi].prim, o, d, t_min, best.t, h)) best.t = h.t, best.part = pi, best.normal = h.normal;
    }
  }
  if (best.part < 0) best.t = 0;
  return best;
}

}  // namespace

RayHit cast_ray(const Scene& scene, Vec3 origin, Vec3 dir, double t_max) {
  return cast(scene, make_groups(scene), origin, dir, t_max);
}

RenderedFrame render(const Scene& scene, const CameraPose& pose, const io::Intrinsics& K, int width, int height) {
  RenderedFrame f;
  f.width = width, f.height = height;
  const size_t n = size_t(width) * height;
  f.depth.assign(n, 0.f), f.part.assign(n, -1), f.cos_incidence.assign(n, 0.f), f.rgb.assign(n * 3, 0.f);
  const auto groups = make_groups(scene);
#pragma omp parallel for schedule(static)
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const double x = (u - K.cx) / K.fx, y = (v - K.cy) / K.fy;
      const Vec3 d = pose.right * x + pose.down * y + pose.forward;  // camera z = 1: t is the depth
      const RayHit h = cast(scene, groups, pose.centre, d, 1e30);
      if (h.part < 0) continue;
      const size_t i = size_t(v) * width + u;
      Vec3 normal = h.normal;
      if (dot(normal, d) > 0) normal = normal * -1.0;  // the side facing the camera
      const Vec3 p = pose.centre + d * h.t;
      const Vec3 c = shade(scene, scene.parts[h.part], p, normal);
      f.depth[i] = float(h.t);
      f.part[i] = h.part;
      f.cos_incidence[i] = float(std::abs(dot(normal, d)) / length(d));
      f.rgb[3 * i] = float(c.x), f.rgb[3 * i + 1] = float(c.y), f.rgb[3 * i + 2] = float(c.z);
    }
  return f;
}

}  // namespace esam::synth
