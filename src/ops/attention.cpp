// Attention op: operand checks, the texel-path and query-block choice of shaders/attention_bias.comp.
#include "esam/ops/attention.h"

#include <algorithm>
#include <string>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/fast_div.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {

constexpr uint32_t kWorkgroup = 64;
constexpr uint32_t kMaxHeadDim = 64;

struct AttentionPush {
  uint32_t total, queries, keys, head_dim, heads;
  uint32_t qblocks, qblk_magic, qblk_shift, head_magic, head_shift;
  uint32_t q[4], k[4], v[4], o[4];  // off, batch, row, head strides
  float scale;
};

// Last element + 1 that an operand addresses for `rows` rows per batch.
uint64_t extent(const AttentionOperand& x, const AttentionArgs& a, uint32_t rows) {
  return uint64_t(x.off) + uint64_t(a.batch - 1) * x.batch_stride + uint64_t(rows - 1) * x.row_stride +
         uint64_t(a.heads - 1) * x.head_stride + a.head_dim;
}

bool vec4_operand(const AttentionOperand& x) {
  return x.off % 4 == 0 && x.batch_stride % 4 == 0 && x.row_stride % 4 == 0 && x.head_stride % 4 == 0 &&
         x.tensor->view.offset % 16 == 0;
}

// Query rows per invocation: q and the accumulators take 2·QB·HD4 vec4 registers; keep that near 64.
uint32_t query_block(uint32_t hd4, uint32_t queries) {
  uint32_t qb = std::max<uint32_t>(1, 32 / hd4);
  qb = std::min<uint32_t>(qb, 8);
  // A short query list (e.g. the decoder's 7 tokens) fits one block when the registers allow it.
  if (queries > qb && queries <= 8 && queries * hd4 <= 64) qb = queries;
  return std::min(qb, std::max<uint32_t>(queries, 1));
}

}  // namespace

void attention(gpu::Recorder& rec, const AttentionOperand& q, const AttentionOperand& k, const AttentionOperand& v,
               const AttentionOperand& out, const AttentionArgs& a) {
  const char* where = "attention";
  require(a.head_dim >= 1 && a.head_dim <= kMaxHeadDim, where,
          "head_dim must be in [1, 64], got " + std::to_string(a.head_dim));
  const struct {
    const AttentionOperand* x;
    const char* name;
    uint32_t rows;
  } ops_[] = {{&q, "q", a.queries}, {&k, "k", a.keys}, {&v, "v", a.keys}, {&out, "out", a.queries}};
  for (const auto& o : ops_) {
    require(o.x->tensor != nullptr, where, std::string(o.name) + " has no tensor");
    require(o.x->tensor->dtype == DType::f32, where,
            std::string(o.name) + " must be f32, got " + o.x->tensor->describe());
    detail::require_u32_elements(uint64_t(o.x->tensor->numel()), where,
                                 std::string(o.name) + " " + o.x->tensor->describe());
  }
  if (a.batch == 0 || a.heads == 0 || a.queries == 0) return;
  require(a.keys >= 1, where, "keys must be >= 1 when there are queries (softmax over no keys)");
  for (const auto& o : ops_) {
    const uint64_t last = extent(*o.x, a, o.rows);
    require(last <= uint64_t(o.x->tensor->numel()), where,
            std::string(o.name) + " " + o.x->tensor->describe() + " is too small: batch " + std::to_string(a.batch) +
                " × " + std::to_string(o.rows) + " rows × " + std::to_string(a.heads) + " heads of " +
                std::to_string(a.head_dim) + " at offset " + std::to_string(o.x->off) + " address up to element " +
                std::to_string(last));
  }
  for (const auto* x : {&q, &k, &v})
    require(!detail::overlaps(*out.tensor, *x->tensor), where,
            std::string("out must not overlap ") + (x == &q   ? "q"
                                                    : x == &k ? "k"
                                                              : "v"));
  if (a.bias) {
    require(a.bias->dtype == DType::f32 && a.bias->numel() == int64_t(a.heads) * int64_t(a.queries) * int64_t(a.keys),
            where,
            "bias must be f32 [heads, queries, keys] = [" + std::to_string(a.heads) + ", " + std::to_string(a.queries) +
                ", " + std::to_string(a.keys) + "], got " + a.bias->describe());
    require(!detail::overlaps(*out.tensor, *a.bias), where, "out must not overlap bias");
    detail::require_u32_elements(uint64_t(a.bias->numel()), where, "bias " + a.bias->describe());
  }
  const auto& caps = rec.context().caps();
  // The device's loop limit per invocation (DeviceCaps::loop_budget): the kernel loops over the keys in
  // blocks of 64 (every other loop is unrolled).
  const uint64_t iterations = uint64_t(a.keys) + 2 * (a.keys / 64 + 1) + 1;
  require(caps.loops_below_budget(iterations), where,
          std::to_string(a.keys) + " keys are more than one invocation may loop over on " + caps.name + " (" +
              caps.loop_limit_note() + ")");

  const bool vec4 = a.head_dim % 4 == 0 && vec4_operand(q) && vec4_operand(k) && vec4_operand(v) && vec4_operand(out);
  const uint32_t hd4 = (a.head_dim + 3) / 4;
  const uint32_t qb = query_block(hd4, a.queries);
  const uint32_t qblocks = uint32_t(detail::ceil_div(a.queries, qb));
  const uint64_t total = uint64_t(qblocks) * a.heads * a.batch;
  detail::require_u32_elements(total, where, "the invocation grid");
  const auto qdiv = detail::fast_div(qblocks), hdiv = detail::fast_div(a.heads);
  const uint32_t unit = vec4 ? 4 : 1;
  auto pack = [&](const AttentionOperand& x, uint32_t* dst) {
    dst[0] = x.off / unit, dst[1] = x.batch_stride / unit, dst[2] = x.row_stride / unit, dst[3] = x.head_stride / unit;
  };
  AttentionPush push{uint32_t(total), a.queries,  a.keys, a.head_dim, a.heads, qblocks, qdiv.magic, qdiv.shift,
                     hdiv.magic,      hdiv.shift, {},     {},         {},      {},      a.scale};
  pack(q, push.q);
  pack(k, push.k);
  pack(v, push.v);
  pack(out, push.o);
  auto& p = rec.context().pipeline("attention_bias", {{"local_size_x", kWorkgroup},
                                                      {"HD4", hd4},
                                                      {"QB", qb},
                                                      {"VEC4", vec4 ? 1u : 0u},
                                                      {"HAS_BIAS", a.bias ? 1u : 0u}});
  const auto g = detail::flat_grid(detail::ceil_div(total, kWorkgroup), where);
  rec.dispatch(p,
               {gpu::in(*q.tensor, unit), gpu::in(*k.tensor, unit), gpu::in(*v.tensor, unit),
                gpu::in(a.bias ? *a.bias : *q.tensor), gpu::out(*out.tensor)},
               push, g.x, g.y, 1, where);
}

}  // namespace esam::ops
