// Merge similarity op: shape checks and the dispatch of shaders/merge_similarity.comp.
#include "esam/ops/similarity.h"

#include "esam/error.h"
#include "esam/gpu/context.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

void merge_similarity(gpu::Recorder& rec, const Tensor& prev_feats, const Tensor& cur_feats, const Tensor& prev_boxes,
                      const Tensor& cur_boxes, const Tensor* prev_labels, const Tensor* cur_labels, const Tensor& out) {
  const char* where = "merge_similarity";
  auto is2d = [](const Tensor& t, DType dt) { return t.dtype == dt && t.shape.size() == 2; };
  require(is2d(prev_feats, DType::f32) && is2d(cur_feats, DType::f32) && prev_feats.shape[1] == cur_feats.shape[1],
          where,
          "features must be f32 [M, D] and [K, D], got " + prev_feats.describe() + " and " + cur_feats.describe());
  const int64_t M = prev_feats.shape[0], K = cur_feats.shape[0], D = prev_feats.shape[1];
  require(is2d(prev_boxes, DType::f32) && prev_boxes.shape == gpu::Shape{M, 6} && is2d(cur_boxes, DType::f32) &&
              cur_boxes.shape == gpu::Shape{K, 6},
          where, "boxes must be f32 [M, 6] and [K, 6], got " + prev_boxes.describe() + " and " + cur_boxes.describe());
  require(!prev_labels == !cur_labels, where, "give labels for both sides or for neither");
  if (prev_labels)
    require(prev_labels->dtype == DType::i32 && prev_labels->numel() == M && cur_labels->dtype == DType::i32 &&
                cur_labels->numel() == K,
            where, "labels must be i32 [M] and [K]");
  require(out.dtype == DType::f32 && out.shape == gpu::Shape{M, K}, where,
          "out must be f32 [" + std::to_string(M) + ", " + std::to_string(K) + "], got " + out.describe());
  require(M <= 65535, where, std::to_string(M) + " stored instances exceed one dispatch column (65535)");
  if (M == 0 || K == 0) return;
  const bool vec4 = D % 4 == 0;
  constexpr uint32_t kWorkgroup = 64;
  auto& p = rec.context().pipeline(
      "merge_similarity", {{"local_size_x", kWorkgroup}, {"VEC4", vec4 ? 1u : 0u}, {"LABELS", prev_labels ? 1u : 0u}});
  struct {
    uint32_t M, K, D;
  } push{uint32_t(M), uint32_t(K), uint32_t(D)};
  const Tensor& pl = prev_labels ? *prev_labels : prev_boxes;  // unused binding when class-agnostic
  const Tensor& cl = cur_labels ? *cur_labels : cur_boxes;
  const uint32_t c = vec4 ? 4 : 1;
  rec.dispatch(p,
               {gpu::in(prev_feats, c), gpu::in(cur_feats, c), gpu::in(prev_boxes), gpu::in(cur_boxes), gpu::in(pl),
                gpu::in(cl), gpu::out(out)},
               push, uint32_t((K + kWorkgroup - 1) / kWorkgroup), uint32_t(M), 1, "merge_similarity");
}

}  // namespace esam::ops
