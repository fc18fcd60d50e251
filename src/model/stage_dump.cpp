#include "model/stage_dump.h"

#include <cstdio>
#include <filesystem>

#include "esam/error.h"
#include "model/npy.h"

namespace esam::model {

StageDump::StageDump(gpu::Context& ctx, const std::string& dir, size_t frame) : ctx_(ctx) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%04zu", frame);
  dir_ = (std::filesystem::path(dir) / name).string();
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  require(!ec, "stage dump", "cannot create " + dir_ + ": " + ec.message());
}

void StageDump::f32(const std::string& name, const gpu::Tensor& t) {
  require(t.dtype == gpu::DType::f32, "stage dump", name + " is not f32");
  std::vector<float> v(size_t(t.numel()));
  if (!v.empty()) ctx_.download(t, v.data(), v.size() * 4);
  write_npy(dir_ + "/" + name + ".npy", v.data(), std::vector<int64_t>(t.shape.begin(), t.shape.end()));
}

void StageDump::coords(const std::string& name, const gpu::Tensor& t) {
  const int64_t n = t.shape.empty() ? 0 : t.shape[0];
  std::vector<int32_t> v4(size_t(n) * 4), v3(size_t(n) * 3);
  if (n) ctx_.download(t, v4.data(), v4.size() * 4);
  for (int64_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) v3[size_t(3 * i + d)] = v4[size_t(4 * i + d)];
  write_npy(dir_ + "/" + name + ".npy", v3.data(), {n, 3});
}

void StageDump::instances(const FrameInstances& inst) {
  const int64_t k = int64_t(inst.size());
  write_npy(dir_ + "/inst_masks.npy", inst.masks.data(), {k, inst.num_points});
  write_npy(dir_ + "/inst_scores.npy", inst.scores.data(), {k});
  write_npy(dir_ + "/inst_boxes.npy", inst.boxes.data(), {k, 6});
  write_npy(dir_ + "/inst_merge_feats.npy", inst.merge_features.data(), {k, inst.merge_dim});
}

}  // namespace esam::model
