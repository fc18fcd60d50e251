#include "session/frame_dump.h"

#include <algorithm>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "model/frame_npy.h"
#include "model/npy.h"
#include "output/atomic_file.h"

namespace esam::session {

void dump_frame(const std::string& dir, const pipeline::PreparedFrame& frame, const model::FrameInstances& inst) {
  char name[32];
  std::snprintf(name, sizeof name, "/frame_%04zu", frame.index);
  const std::string d = dir + name;
  output::ensure_directory(d);
  nlohmann::json meta = {{"index", frame.index}, {"name", frame.name}, {"skipped", frame.skipped}};
  if (!frame.skipped) {
    const int64_t N = int64_t(frame.input.num_points()), K = int64_t(inst.size());
    std::vector<uint8_t> colors(size_t(3 * N));
    for (size_t i = 0; i < colors.size(); ++i)
      colors[i] = uint8_t(std::min(255.f, std::max(0.f, frame.rgb255[i] + 0.5f)));
    model::write_frame_input(d, frame.input);
    model::write_npy(d + "/colors.npy", colors.data(), {N, 3});
    if (frame.pixels.size() == size_t(N)) {  // lets tools join per-pixel ground truth (tools/train)
      model::write_npy(d + "/pixels.npy", frame.pixels.data(), {N});
      meta["width"] = frame.width, meta["height"] = frame.height;
    }
    // Per-point ground truth when the recording has it (training data for tools/train).
    for (const auto& [name, gt] :
         {std::pair{"gt_instance", &frame.gt_instance}, std::pair{"gt_semantic", &frame.gt_semantic}})
      if (gt->size() == size_t(N)) {
        std::vector<int32_t> v(gt->begin(), gt->end());
        model::write_npy(d + "/" + name + ".npy", v.data(), {N});
      }
    model::write_npy(d + "/inst_masks.npy", inst.masks.data(), {K, N});
    model::write_npy(d + "/inst_scores.npy", inst.scores.data(), {K});
    model::write_npy(d + "/inst_labels.npy", inst.labels.data(), {K});
    model::write_npy(d + "/inst_boxes.npy", inst.boxes.data(), {K, 6});
    if (inst.merge_dim > 0)
      model::write_npy(d + "/inst_merge_feats.npy", inst.merge_features.data(), {K, inst.merge_dim});
  }
  output::write_file_atomic(d + "/meta.json", meta.dump(1) + "\n");
}

}  // namespace esam::session
