// Host side of the decoder's own kernels: argument checks, loop-budget guards and one flat dispatch each.
#include "model/decoder_kernels.h"

#include <cmath>
#include <string>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/fast_div.h"
#include "ops/flat_grid.h"

namespace esam::model::kernels {

using gpu::DType;
using gpu::Shape;
using gpu::Tensor;

namespace {

constexpr uint32_t kWorkgroup = 64;

void expect(const Tensor& t, DType dt, const Shape& shape, const char* where, const char* name) {
  require(t.dtype == dt && t.shape == shape, where,
          std::string(name) + " must be " + gpu::dtype_name(dt) + gpu::shape_str(shape) + ", got " + t.describe());
}

// The device's loop limit per invocation (DeviceCaps::loop_budget).
void require_loop_budget(gpu::Recorder& rec, uint64_t iterations, const char* where, const std::string& what) {
  const auto& caps = rec.context().caps();
  require(caps.loops_below_budget(iterations), where,
          what + " needs " + std::to_string(iterations) + " loop iterations in one invocation, more than " + caps.name +
              " runs (" + caps.loop_limit_note() + ")");
}

template <class P>
void flat_dispatch(gpu::Recorder& rec, const char* shader, gpu::SpecConstants spec,
                   std::initializer_list<gpu::Arg> args, const P& push, uint64_t invocations, const char* where) {
  if (invocations == 0) return;
  ops::detail::require_u32_elements(invocations, where, "the invocation count");
  spec.insert(spec.begin(), {"local_size_x", kWorkgroup});
  auto& p = rec.context().pipeline(shader, spec);
  const auto g = ops::detail::flat_grid(ops::detail::ceil_div(invocations, kWorkgroup), where);
  rec.dispatch(p, args, push, g.x, g.y, 1, where);
}

// Query rows per attention invocation: each key/value texel fetched then serves that many queries
// (KernelTuning::attention_query_block, 1..4).
uint32_t attention_query_block(const gpu::Context& ctx) {
  const uint32_t n = ctx.options().tuning.attention_query_block;
  return n >= 1 && n <= 4 ? n : 4;
}

}  // namespace

void gap_normalize(gpu::Recorder& rec, const Tensor& xyz, const Tensor& ids, const Tensor& mean, const Tensor& max,
                   const Tensor& negmin, const Tensor& out) {
  const char* where = "gap_normalize";
  require(xyz.shape.size() == 2 && xyz.shape[1] == 3, where, "xyz must be f32 [N, 3], got " + xyz.describe());
  const int64_t N = xyz.shape[0];
  expect(xyz, DType::f32, {N, 3}, where, "xyz");
  require(ids.dtype == DType::i32 && ids.numel() == N, where, "ids must be i32 [N], got " + ids.describe());
  require(mean.shape.size() == 2, where, "mean must be f32 [M, 3], got " + mean.describe());
  const int64_t M = mean.shape[0];
  expect(mean, DType::f32, {M, 3}, where, "mean");
  expect(max, DType::f32, {M, 3}, where, "max");
  expect(negmin, DType::f32, {M, 3}, where, "negmin");
  expect(out, DType::f32, {N, 3}, where, "out");
  struct {
    uint32_t N;
  } push{uint32_t(N)};
  flat_dispatch(rec, "gap_normalize", {},
                {gpu::in(xyz), gpu::in(ids), gpu::in(mean), gpu::in(max), gpu::in(negmin), gpu::out(out)}, push,
                uint64_t(N), where);
}

void gap_weights(gpu::Recorder& rec, const Tensor& hidden, const Tensor& v, const Tensor& feats, const Tensor& w,
                 const Tensor& weighted) {
  const char* where = "gap_weights";
  require(feats.dtype == DType::f32 && feats.shape.size() == 2, where,
          "feats must be f32 [N, C], got " + feats.describe());
  const int64_t N = feats.shape[0], C = feats.shape[1];
  require(hidden.dtype == DType::f32 && hidden.shape.size() == 2 && hidden.shape[0] == N, where,
          "hidden must be f32 [" + std::to_string(N) + ", Ch], got " + hidden.describe());
  const int64_t Ch = hidden.shape[1];
  require(v.dtype == DType::f32 && v.numel() == Ch, where,
          "v must be f32 [" + std::to_string(Ch) + "], got " + v.describe());
  require(w.dtype == DType::f32 && w.numel() == N, where, "w must be f32 [N], got " + w.describe());
  expect(weighted, DType::f32, {N, C}, where, "weighted");
  require_loop_budget(rec, uint64_t(C + Ch), where, "a point row of " + std::to_string(C + Ch) + " channels");
  struct {
    uint32_t N, C, Ch;
  } push{uint32_t(N), uint32_t(C), uint32_t(Ch)};
  flat_dispatch(rec, "gap_weights", {}, {gpu::in(hidden), gpu::in(v), gpu::in(feats), gpu::out(w), gpu::out(weighted)},
                push, uint64_t(N), where);
}

void point_mask_input(gpu::Recorder& rec, const Tensor& xyz, const Tensor& feats, const Tensor& out) {
  const char* where = "point_mask_input";
  require(feats.dtype == DType::f32 && feats.shape.size() == 2 && feats.shape[1] % 4 == 0, where,
          "feats must be f32 [N, C] with C a multiple of 4, got " + feats.describe());
  const int64_t N = feats.shape[0], C = feats.shape[1];
  expect(xyz, DType::f32, {N, 3}, where, "xyz");
  expect(out, DType::f32, {N, C + 4}, where, "out");
  require(feats.view.offset % 16 == 0 && out.view.offset % 16 == 0, where, "feats and out must be 16-byte aligned");
  ops::detail::require_u32_elements(uint64_t(N) * uint64_t(C + 4), where, "out " + out.describe());
  struct {
    uint32_t N, C4;
  } push{uint32_t(N), uint32_t(C / 4)};
  flat_dispatch(rec, "point_mask_input", {}, {gpu::in(xyz), gpu::in(feats, 4), gpu::out(out)}, push, uint64_t(N),
                where);
}

void superpoint_columns(gpu::Recorder& rec, const Tensor& sp_logits, const Tensor& superpoints, const Tensor& out) {
  const char* where = "superpoint_columns";
  require(sp_logits.dtype == DType::f32 && sp_logits.shape.size() == 2, where,
          "sp_logits must be f32 [Q, M], got " + sp_logits.describe());
  require(superpoints.dtype == DType::i32 && superpoints.shape.size() == 1, where,
          "superpoints must be i32 [N], got " + superpoints.describe());
  const int64_t Q = sp_logits.shape[0], M = sp_logits.shape[1], N = superpoints.shape[0];
  expect(out, DType::f32, {Q, N}, where, "out");
  const uint64_t total = uint64_t(Q) * uint64_t(N);
  require(total < (uint64_t(1) << 31), where, "out " + out.describe() + " has more than 2^31 elements");
  if (total == 0) return;
  require(M >= 1, where, "sp_logits has no superpoint columns");
  const auto div = ops::detail::fast_div(uint32_t(N));
  struct {
    uint32_t total, N, n_magic, n_shift, M;
  } push{uint32_t(total), uint32_t(N), div.magic, div.shift, uint32_t(M)};
  flat_dispatch(rec, "superpoint_columns", {}, {gpu::in(sp_logits), gpu::in(superpoints), gpu::out(out)}, push, total,
                where);
}

void attention_block_mask(gpu::Recorder& rec, const Tensor& logits, const Tensor& blocked) {
  const char* where = "attention_block_mask";
  require(logits.dtype == DType::f32 && logits.shape.size() == 2, where,
          "logits must be f32 [R, C], got " + logits.describe());
  expect(blocked, DType::u32, logits.shape, where, "blocked");
  const uint64_t R = uint64_t(logits.shape[0]), C = uint64_t(logits.shape[1]);
  ops::detail::require_u32_elements(R * C, where, "logits " + logits.describe());
  require_loop_budget(rec, 2 * C, where, "a mask row of " + std::to_string(C) + " entries");
  struct {
    uint32_t R, C;
  } push{uint32_t(R), uint32_t(C)};
  flat_dispatch(rec, "attention_block_mask", {}, {gpu::in(logits), gpu::out(blocked)}, push, C == 0 ? 0 : R, where);
}

void segment_starts(gpu::Recorder& rec, const Tensor& sorted, uint32_t S, const Tensor& start) {
  const char* where = "segment_starts";
  require(sorted.dtype == DType::u32, where, "sorted must be u32 [n], got " + sorted.describe());
  expect(start, DType::i32, {int64_t(S) + 1}, where, "start");
  struct {
    uint32_t n, S;
  } push{uint32_t(sorted.numel()), S};
  flat_dispatch(rec, "segment_starts", {}, {gpu::in(sorted), gpu::out(start)}, push, uint64_t(sorted.numel()) + 1,
                where);
}

void pool_block_score(gpu::Recorder& rec, const Tensor& logits, const Tensor& row_max, const Tensor& w,
                      const Tensor& order, const Tensor& start, const Tensor& score) {
  const char* where = "pool_block_score";
  require(logits.dtype == DType::f32 && logits.shape.size() == 2, where,
          "logits must be f32 [Q, N], got " + logits.describe());
  const int64_t Q = logits.shape[0], N = logits.shape[1];
  require(row_max.dtype == DType::f32 && row_max.numel() == Q, where,
          "row_max must be f32 [Q], got " + row_max.describe());
  require(w.dtype == DType::f32 && w.numel() == N, where, "w must be f32 [N], got " + w.describe());
  require(order.dtype == DType::i32 && order.numel() == N, where, "order must be i32 [N], got " + order.describe());
  require(start.dtype == DType::i32 && start.shape.size() == 1 && start.shape[0] >= 1, where,
          "start must be i32 [M + 1], got " + start.describe());
  const int64_t M = start.shape[0] - 1;
  expect(score, DType::f32, {Q, M}, where, "score");
  ops::detail::require_u32_elements(uint64_t(Q) * uint64_t(N), where, "logits " + logits.describe());
  // One invocation walks one superpoint's points; a superpoint has at most N points.
  require_loop_budget(rec, uint64_t(N), where, "a superpoint of up to " + std::to_string(N) + " points");
  struct {
    uint32_t Q, M, N;
  } push{uint32_t(Q), uint32_t(M), uint32_t(N)};
  flat_dispatch(rec, "pool_block_score", {},
                {gpu::in(logits), gpu::in(row_max), gpu::in(w), gpu::in(order), gpu::in(start), gpu::out(score)}, push,
                uint64_t(Q) * uint64_t(M), where);
}

void pool_block_mask(gpu::Recorder& rec, const Tensor& score, const Tensor& blocked) {
  const char* where = "pool_block_mask";
  require(score.dtype == DType::f32 && score.shape.size() == 2, where,
          "score must be f32 [Q, M], got " + score.describe());
  expect(blocked, DType::u32, score.shape, where, "blocked");
  const uint64_t Q = uint64_t(score.shape[0]), M = uint64_t(score.shape[1]);
  require_loop_budget(rec, 2 * M, where, "a row of " + std::to_string(M) + " superpoints");
  struct {
    uint32_t Q, M;
  } push{uint32_t(Q), uint32_t(M)};
  flat_dispatch(rec, "pool_block_mask", {}, {gpu::in(score), gpu::out(blocked)}, push, M == 0 ? 0 : Q, where);
}

void masked_attention(gpu::Recorder& rec, RowsView q, RowsView k, RowsView v, uint32_t rows, uint32_t keys,
                      uint32_t heads, uint32_t head_dim, const Tensor* mask, const Tensor& out, uint32_t query_block) {
  const char* where = "masked_attention";
  require(query_block <= 4, where, "query_block must be 0 (default) or 1..4, got " + std::to_string(query_block));
  require(head_dim % 4 == 0 && head_dim >= 4 && head_dim <= 64 && heads >= 1, where,
          "head dim must be a multiple of 4 in [4, 64] and heads >= 1, got " + std::to_string(heads) + " heads of " +
              std::to_string(head_dim));
  const uint32_t D = heads * head_dim;
  auto check_view = [&](const RowsView& r, uint32_t n, const char* name) {
    require(r.tensor && r.tensor->dtype == DType::f32, where, std::string(name) + " must be an f32 tensor");
    require(r.offset % 4 == 0 && r.stride % 4 == 0 && r.stride >= D, where,
            std::string(name) + ": offset and stride must be multiples of 4 and the stride must cover heads·d");
    require(n == 0 || uint64_t(r.offset) + uint64_t(n - 1) * r.stride + D <= uint64_t(r.tensor->numel()), where,
            std::string(name) + " " + r.tensor->describe() + " is too small for " + std::to_string(n) + " rows");
    require(r.tensor->view.offset % 16 == 0, where, std::string(name) + " must start 16-byte aligned");
  };
  check_view(q, rows, "q");
  check_view(k, keys, "k");
  check_view(v, keys, "v");
  if (mask) expect(*mask, DType::u32, {int64_t(rows), int64_t(keys)}, where, "mask");
  expect(out, DType::f32, {int64_t(rows), int64_t(D)}, where, "out");
  if (rows == 0) return;
  const uint32_t qb = query_block ? query_block : attention_query_block(rec.context());
  require_loop_budget(rec, 2ull * keys * (1 + 2ull * head_dim / 4) + 2ull * head_dim / 4, where,
                      std::to_string(keys) + " keys");
  struct {
    uint32_t rows, keys, heads, q_off, q_stride, k_off, k_stride, v_off, v_stride, out_stride;
    float scale_div;
  } push{rows,
         keys,
         heads,
         q.offset / 4,
         q.stride / 4,
         k.offset / 4,
         k.stride / 4,
         v.offset / 4,
         v.stride / 4,
         D / 4,
         float(std::sqrt(double(head_dim)))};
  flat_dispatch(rec, "masked_attention", {{"HD4", head_dim / 4}, {"HAS_MASK", mask ? 1u : 0u}, {"QB", qb}},
                {gpu::in(*q.tensor, 4), gpu::in(*k.tensor, 4), gpu::in(*v.tensor, 4), gpu::in(mask ? *mask : *q.tensor),
                 gpu::out(out)},
                push, ops::detail::ceil_div(rows, qb) * heads, where);
}

void topk_rank(gpu::Recorder& rec, const Tensor& probs, uint32_t classes, uint32_t k, const Tensor& pair,
               const Tensor& query, const Tensor& score) {
  const char* where = "topk_rank";
  require(probs.dtype == DType::f32 && probs.shape.size() == 2, where,
          "probs must be f32 [Q, C], got " + probs.describe());
  const uint64_t Q = uint64_t(probs.shape[0]), C = uint64_t(probs.shape[1]);
  require(classes >= 1 && classes <= C, where, "classes must be in [1, C], got " + std::to_string(classes));
  require(k <= Q * classes, where,
          "k = " + std::to_string(k) + " exceeds the " + std::to_string(Q * classes) + " candidates");
  expect(pair, DType::i32, {int64_t(k)}, where, "pair");
  expect(query, DType::i32, {int64_t(k)}, where, "query");
  expect(score, DType::f32, {int64_t(k)}, where, "score");
  require_loop_budget(rec, Q * classes, where, std::to_string(Q * classes) + " top-k candidates");
  struct {
    uint32_t Q, C, classes, k;
  } push{uint32_t(Q), uint32_t(C), classes, k};
  flat_dispatch(rec, "topk_rank", {}, {gpu::in(probs), gpu::out(pair), gpu::out(query), gpu::out(score)}, push,
                k == 0 ? 0 : Q * classes, where);
}

void instance_mask_stats(gpu::Recorder& rec, const Tensor& logits, float thr, const Tensor& prob, const Tensor& binary,
                         const Tensor& stats) {
  const char* where = "instance_mask_stats";
  require(logits.dtype == DType::f32 && logits.shape.size() == 2, where,
          "logits must be f32 [K, N], got " + logits.describe());
  const int64_t K = logits.shape[0], N = logits.shape[1];
  expect(prob, DType::f32, {K, N}, where, "prob");
  expect(binary, DType::u32, {K, N}, where, "binary");
  expect(stats, DType::f32, {K, 4}, where, "stats");
  ops::detail::require_u32_elements(uint64_t(K) * uint64_t(N), where, "logits " + logits.describe());
  require_loop_budget(rec, uint64_t(N), where, "a mask of " + std::to_string(N) + " points");
  struct {
    uint32_t K, N;
    float thr;
  } push{uint32_t(K), uint32_t(N), thr};
  flat_dispatch(rec, "instance_mask_stats", {}, {gpu::in(logits), gpu::out(prob), gpu::out(binary), gpu::out(stats)},
                push, uint64_t(K), where);
}

void soft_intersections(gpu::Recorder& rec, const Tensor& prob, const Tensor& inter) {
  const char* where = "soft_intersections";
  require(prob.dtype == DType::f32 && prob.shape.size() == 2, where, "prob must be f32 [K, N], got " + prob.describe());
  const int64_t K = prob.shape[0], N = prob.shape[1];
  expect(inter, DType::f32, {K, K}, where, "inter");
  ops::detail::require_u32_elements(uint64_t(K) * uint64_t(N), where, "prob " + prob.describe());
  const bool vec4 = N % 4 == 0 && prob.view.offset % 16 == 0;
  require_loop_budget(rec, uint64_t(vec4 ? N / 4 : N), where, "masks of " + std::to_string(N) + " points");
  struct {
    uint32_t K, N;
  } push{uint32_t(K), uint32_t(N)};
  flat_dispatch(rec, "soft_intersections", {{"VEC4", vec4 ? 1u : 0u}}, {gpu::in(prob, vec4 ? 4 : 1), gpu::out(inter)},
                push, uint64_t(K) * uint64_t(K), where);
}

void l2_normalize_rows(gpu::Recorder& rec, const Tensor& x, const Tensor& out, float eps) {
  const char* where = "l2_normalize_rows";
  require(x.dtype == DType::f32 && x.shape.size() == 2, where, "x must be f32 [R, C], got " + x.describe());
  expect(out, DType::f32, x.shape, where, "out");
  const uint64_t C = uint64_t(x.shape[1]);
  require_loop_budget(rec, 2 * C, where, "a row of " + std::to_string(C));
  struct {
    uint32_t R, C;
    float eps;
  } push{uint32_t(x.shape[0]), uint32_t(C), eps};
  flat_dispatch(rec, "l2_normalize_rows", {}, {gpu::in(x), gpu::out(out)}, push, uint64_t(x.shape[0]), where);
}

}  // namespace esam::model::kernels
