#include "synth/ground_truth.h"

#include <cmath>
#include <map>

namespace esam::synth {

GtFrame ground_truth_frame(const Scene& scene, const RenderedFrame& f) {
  GtFrame g;
  g.width = f.width, g.height = f.height;
  const size_t n = size_t(f.width) * f.height;
  g.instance.assign(n, 0), g.part.assign(n, 0), g.semantic.assign(n, 0);
  g.depth = f.depth;
  for (size_t i = 0; i < n; ++i) {
    if (f.part[i] < 0) continue;
    const Part& p = scene.parts[f.part[i]];
    g.part[i] = uint16_t(p.id);
    g.semantic[i] = uint8_t(p.class_id);
    if (p.object >= 0) g.instance[i] = uint16_t(scene.objects[p.object].instance);
  }
  return g;
}

MeshVertices sample_mesh_vertices(const Scene& scene, double spacing, double patch_size) {
  MeshVertices m;
  std::map<std::pair<int, int>, int> segment_of;  // (part, patch) → segment id, first occurrence order
  std::vector<Aabb> boxes;
  for (const auto& p : scene.parts) boxes.push_back(bounds(p.prim));
  std::vector<SurfaceSample> samples;
  for (size_t pi = 0; pi < scene.parts.size(); ++pi) {
    const Part& part = scene.parts[pi];
    samples.clear();
    sample_surface(part.prim, spacing, patch_size, samples);
    for (const auto& s : samples) {
      const Vec3 probe = s.position + s.normal * 0.002;
      bool hidden = probe.x < 0 || probe.y < 0 || probe.z < 0 || probe.x > scene.room.x || probe.y > scene.room.y ||
                    probe.z > scene.room.z;
      for (size_t q = 0; q < scene.parts.size() && !hidden; ++q)
        hidden = q != pi && boxes[q].contains(probe) && inside(scene.parts[q].prim, probe, 1e-6);  // margin: coincident faces must not depend on rounding
      if (hidden) continue;
      const Vec3 c = shade(scene, part, s.position, s.normal);
      for (double v : {s.position.x, s.position.y, s.position.z}) m.xyzrgb.push_back(float(v));
      for (double v : {c.x, c.y, c.z}) m.xyzrgb.push_back(float(std::clamp(std::round(255 * v), 0.0, 255.0)));
      const int cls = part.class_id;
      m.semantic.push_back(cls);
      m.instance.push_back(part.object >= 0 ? scene.objects[part.object].encoded_id() : 0);
      const auto key = std::make_pair(int(pi), s.patch);
      auto it = segment_of.find(key);
      if (it == segment_of.end()) it = segment_of.emplace(key, int(segment_of.size())).first;
      m.segment.push_back(it->second);
      m.part.push_back(int(pi));
    }
  }
  return m;
}

}  // namespace esam::synth
