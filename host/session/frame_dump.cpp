#include "session/frame_dump.h"

#include <cstdio>

#include <nlohmann/json.hpp>

#include "output/atomic_file.h"

namespace esam::session {

namespace {

template <class T>
void write_array(const std::string& dir, const std::string& name, const std::vector<T>& v, std::vector<size_t> shape,
                 const char* dtype, nlohmann::json& meta) {
  output::write_file_atomic(dir + "/" + name + ".bin",
                            std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)));
  meta[name] = {{"dtype", dtype}, {"shape", shape}};
}

}  // namespace

void dump_frame(const std::string& dir, const pipeline::PreparedFrame& frame, const model::FrameInstances& inst) {
  char name[32];
  std::snprintf(name, sizeof name, "/frame_%04zu", frame.index);
  const std::string d = dir + name;
  output::ensure_directory(d);
  nlohmann::json meta = {{"index", frame.index}, {"name", frame.name}, {"skipped", frame.skipped}};
  if (!frame.skipped) {
    const size_t N = frame.input.num_points(), K = inst.size();
    std::vector<float> pts(6 * N);
    for (size_t i = 0; i < N; ++i)
      for (int a = 0; a < 3; ++a) pts[6 * i + a] = frame.input.xyz[3 * i + a], pts[6 * i + 3 + a] = frame.rgb255[3 * i + a];
    write_array(d, "points", pts, {N, 6}, "f4", meta);
    write_array(d, "superpoints", frame.input.superpoints, {N}, "i4", meta);
    write_array(d, "inst_masks", inst.masks, {K, N}, "u1", meta);
    write_array(d, "inst_scores", inst.scores, {K}, "f4", meta);
    write_array(d, "inst_labels", inst.labels, {K}, "i4", meta);
    write_array(d, "inst_boxes", inst.boxes, {K, 6}, "f4", meta);
    if (inst.merge_dim > 0) write_array(d, "inst_merge_feats", inst.merge_features, {K, size_t(inst.merge_dim)}, "f4", meta);
  }
  output::write_file_atomic(d + "/meta.json", meta.dump(1) + "\n");
}

}  // namespace esam::session
