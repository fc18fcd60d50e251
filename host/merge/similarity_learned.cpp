// The learned rule of similarity_rules.h: packs the state and the frame into tensors and runs
// ops::merge_similarity on the device.
#include <algorithm>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/gpu/recorder.h"
#include "esam/ops/similarity.h"
#include "merge/similarity_rules.h"

namespace esam::merge {

std::vector<float> learned_similarity(gpu::Context& ctx, const std::vector<MergedInstance>& prev,
                                      const std::vector<FrameObservation>& cur, bool class_aware, bool use_box,
                                      bool use_feature) {
  const size_t M = prev.size(), K = cur.size();
  if (M == 0 || K == 0) return {};
  const size_t D = cur[0].feature.size();
  require(D > 0, "learned_similarity", "the frame's instances have no merge features");
  std::vector<float> F, f, B, b;
  std::vector<int32_t> L, l;
  F.reserve(M * D), f.reserve(K * D);
  for (const auto& p : prev) {
    require(
        p.feature.size() == D, "learned_similarity",
        "stored merge features have length " + std::to_string(p.feature.size()) + ", the frame's " + std::to_string(D));
    F.insert(F.end(), p.feature.begin(), p.feature.end());
    B.insert(B.end(), p.box.begin(), p.box.end());
    L.push_back(p.label);
  }
  for (const auto& c : cur) {
    require(c.feature.size() == D, "learned_similarity", "the frame's merge features differ in length");
    f.insert(f.end(), c.feature.begin(), c.feature.end());
    b.insert(b.end(), c.box.begin(), c.box.end());
    l.push_back(c.label);
  }
  if (!use_feature) {  // every feature e_0: F·f = 1
    std::fill(F.begin(), F.end(), 0.f), std::fill(f.begin(), f.end(), 0.f);
    for (size_t i = 0; i < M; ++i) F[i * D] = 1.f;
    for (size_t i = 0; i < K; ++i) f[i * D] = 1.f;
  }
  if (!use_box) {  // every box the unit cube: IoU = 1
    for (size_t i = 0; i < B.size(); ++i) B[i] = (i % 6) < 3 ? 0.f : 1.f;
    for (size_t i = 0; i < b.size(); ++i) b[i] = (i % 6) < 3 ? 0.f : 1.f;
  }
  using gpu::DType;
  gpu::Recorder rec(ctx, 4ull << 20);
  auto tF = rec.scratch(DType::f32, {int64_t(M), int64_t(D)});
  auto tf = rec.scratch(DType::f32, {int64_t(K), int64_t(D)});
  auto tB = rec.scratch(DType::f32, {int64_t(M), 6});
  auto tb = rec.scratch(DType::f32, {int64_t(K), 6});
  auto tL = rec.scratch(DType::i32, {int64_t(M)});
  auto tl = rec.scratch(DType::i32, {int64_t(K)});
  auto out = rec.scratch(DType::f32, {int64_t(M), int64_t(K)});
  ctx.upload(tF, F.data(), F.size() * sizeof(float));
  ctx.upload(tf, f.data(), f.size() * sizeof(float));
  ctx.upload(tB, B.data(), B.size() * sizeof(float));
  ctx.upload(tb, b.data(), b.size() * sizeof(float));
  ctx.upload(tL, L.data(), L.size() * sizeof(int32_t));
  ctx.upload(tl, l.data(), l.size() * sizeof(int32_t));
  ops::merge_similarity(rec, tF, tf, tB, tb, class_aware ? &tL : nullptr, class_aware ? &tl : nullptr, out);
  rec.run();
  std::vector<float> C(M * K);
  ctx.download(out, C.data(), C.size() * sizeof(float));
  return C;
}

}  // namespace esam::merge
