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
        hidden = q != pi && boxes[q].contains(probe) &&
                 inside(scene.parts[q].prim, probe, 1e-6);  // margin: coincident faces must not depend on rounding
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

void mark_observed(const MeshVertices& mesh, const CameraPose& cam, const io::Intrinsics& K, int width, int height,
                   const std::vector<float>& clean_depth, const std::vector<uint16_t>& depth_mm,
                   std::vector<uint8_t>& observed) {
  observed.resize(mesh.size(), 0);
  for (size_t v = 0; v < mesh.size(); ++v) {
    if (observed[v]) continue;
    const Vec3 p{mesh.xyzrgb[6 * v], mesh.xyzrgb[6 * v + 1], mesh.xyzrgb[6 * v + 2]};
    const Vec3 d = p - cam.centre;
    const double z = dot(d, cam.forward);
    if (z <= 1e-3) continue;
    const long u = std::lround(K.fx * dot(d, cam.right) / z + K.cx),
               w = std::lround(K.fy * dot(d, cam.down) / z + K.cy);
    if (u < 0 || w < 0 || u >= width || w >= height) continue;
    const size_t i = size_t(w) * size_t(width) + size_t(u);
    if (depth_mm[i] == 0) continue;
    if (std::abs(double(clean_depth[i]) - z) <= std::max(0.03, 0.02 * z)) observed[v] = 1;
  }
}

MeshVertices select_vertices(const MeshVertices& mesh, const std::vector<uint8_t>& observed) {
  MeshVertices out;
  for (size_t v = 0; v < mesh.size(); ++v) {
    if (!observed[v]) continue;
    out.xyzrgb.insert(out.xyzrgb.end(), mesh.xyzrgb.begin() + long(6 * v), mesh.xyzrgb.begin() + long(6 * v + 6));
    out.instance.push_back(mesh.instance[v]);
    out.semantic.push_back(mesh.semantic[v]);
    out.segment.push_back(mesh.segment[v]);
    out.part.push_back(mesh.part[v]);
  }
  return out;
}

}  // namespace esam::synth
