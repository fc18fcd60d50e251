#include "output/ply_writer.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "output/atomic_file.h"

namespace esam::output {

std::array<uint8_t, 3> display_color(const Scene& scene, size_t p, int32_t owner) {
  if (owner >= 0) return instance_color(size_t(owner));
  const float* c = &scene.points[6 * p + 3];
  const float grey = 0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2];
  std::array<uint8_t, 3> out;
  for (int a = 0; a < 3; ++a) out[size_t(a)] = uint8_t(std::lround(std::clamp(0.3f * c[a] + 0.4f * grey, 0.f, 255.f)));
  return out;
}

std::string ply_bytes(const Scene& scene) {
  const size_t P = scene.num_points();
  const auto owner = point_owner(scene);
  std::string out =
      "ply\nformat binary_little_endian 1.0\ncomment esam-vk instances (instance -1 = none)\n"
      "element vertex " +
      std::to_string(P) +
      "\nproperty float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      "property int instance\nend_header\n";
  const size_t header = out.size(), record = 3 * 4 + 3 + 4;
  out.resize(header + P * record);
  char* w = out.data() + header;
  for (size_t p = 0; p < P; ++p, w += record) {
    std::memcpy(w, &scene.points[6 * p], 12);
    const auto c = display_color(scene, p, owner[p]);
    std::memcpy(w + 12, c.data(), 3);
    const int32_t id = owner[p] < 0 ? -1 : int32_t(scene.instances[size_t(owner[p])].id);
    std::memcpy(w + 15, &id, 4);
  }
  return out;
}

void write_instances_ply(const std::string& path, const Scene& scene) { write_file_atomic(path, ply_bytes(scene)); }

}  // namespace esam::output
