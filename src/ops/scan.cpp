// Exclusive scan and stream compaction: block sums (scan_reduce), a recursive scan of the block sums,
// then a downsweep (scan_block) that rescans each block from its offset. One block scans directly.
#include "esam/ops/scan.h"

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {

struct ScanPush {
  uint32_t n, blocks;
};

// Defaults for lavapipe, where a workgroup barrier is expensive: the workgroup is small and each invocation
// owns a long contiguous run of elements (block = 16 x 64 = 1024 elements).
struct Config {
  uint32_t wg = 16, vecs = 16;  // vecs: RGBA32UI fetches (4 elements each) per invocation
  uint64_t block() const { return uint64_t(wg) * vecs * 4; }
};

Config make_config(const ScanTuning& t, const char* where) {
  Config c;
  if (t.workgroup) c.wg = t.workgroup;
  if (t.items) c.vecs = t.items / 4;
  require(c.wg >= 2 && c.wg <= 1024 && (c.wg & (c.wg - 1)) == 0, where,
          "tuning.workgroup must be a power of two in [2, 1024], got " + std::to_string(t.workgroup));
  require(t.items == 0 || (t.items % 4 == 0 && t.items >= 4 && t.items <= 64), where,
          "tuning.items must be a multiple of 4 in [4, 64], got " + std::to_string(t.items));
  return c;
}

// Scans the n elements of src into out (prefix sums, or with `compact` the indices of the nonzero
// elements); the top level writes the grand total when `total` is given.
void scan_recursive(gpu::Recorder& rec, const char* where, const Tensor& src, uint32_t n, bool predicate, bool compact,
                    const Tensor& out, const Tensor* total, const Config& c) {
  auto& ctx = rec.context();
  const uint64_t blocks = (uint64_t(n) + c.block() - 1) / c.block();
  const ScanPush push{n, uint32_t(blocks)};
  const Tensor dummy = rec.scratch(DType::u32, {1});  // binds the unused outputs
  const uint32_t pred = predicate ? 1 : 0, comp = compact ? 1 : 0;
  if (blocks == 1) {
    auto& p = ctx.pipeline("scan_block", {{"local_size_x", c.wg},
                                          {"VECS", c.vecs},
                                          {"PREDICATE", pred},
                                          {"HAS_OFFSETS", 0},
                                          {"COMPACT", comp},
                                          {"WRITE_TOTAL", total ? 1u : 0u}});
    rec.dispatch(p, {gpu::in(src, 4), gpu::in(src), gpu::out(out), gpu::out(total ? *total : dummy)}, push, 1, 1, 1,
                 "scan_block");
    return;
  }
  const detail::Grid g = detail::flat_grid(blocks, where);
  const Tensor sums = rec.scratch(DType::u32, {int64_t(blocks)});
  const Tensor offsets = rec.scratch(DType::u32, {int64_t(blocks)});
  auto& up = ctx.pipeline("scan_reduce", {{"local_size_x", c.wg}, {"VECS", c.vecs}, {"PREDICATE", pred}});
  rec.dispatch(up, {gpu::in(src, 4), gpu::out(sums)}, push, g.x, g.y, 1, "scan_reduce");
  scan_recursive(rec, where, sums, uint32_t(blocks), false, false, offsets, total, c);
  auto& down = ctx.pipeline("scan_block", {{"local_size_x", c.wg},
                                           {"VECS", c.vecs},
                                           {"PREDICATE", pred},
                                           {"HAS_OFFSETS", 1},
                                           {"COMPACT", comp},
                                           {"WRITE_TOTAL", 0}});
  rec.dispatch(down, {gpu::in(src, 4), gpu::in(offsets), gpu::out(out), gpu::out(dummy)}, push, g.x, g.y, 1,
               "scan_block");
}

void check_total(const Tensor* total, const char* where) {
  if (!total) return;
  require(total->dtype == DType::u32 && total->numel() == 1, where,
          "the total/count output must be a 1-element u32 tensor, got " + total->describe());
}

}  // namespace

void exclusive_scan_u32(gpu::Recorder& rec, const Tensor& in, const Tensor& out, const Tensor* total,
                        const ScanTuning& tuning) {
  const char* where = "exclusive_scan_u32";
  const Config c = make_config(tuning, where);
  require(in.dtype == DType::u32 && out.dtype == DType::u32, where,
          "expects u32 tensors, got " + in.describe() + " -> " + out.describe());
  require(in.numel() == out.numel(), where, "in " + in.describe() + " and out " + out.describe() + " differ in size");
  require(uint64_t(in.numel()) <= UINT32_MAX, where, "more than 2^32-1 elements: " + in.describe());
  check_total(total, where);
  require(!detail::overlaps(in, out), where, "in and out must not overlap (no in-place scan)");
  require(!total || (!detail::overlaps(*total, in) && !detail::overlaps(*total, out)), where,
          "total must not overlap in or out");
  const uint32_t n = uint32_t(in.numel());
  if (n == 0) {
    if (total) rec.fill(*total, 0);
    return;
  }
  scan_recursive(rec, where, in, n, false, false, out, total, c);
}

void compact(gpu::Recorder& rec, const Tensor& flags, const Tensor& indices_out, const Tensor& count_out,
             const ScanTuning& tuning) {
  const char* where = "compact";
  const Config c = make_config(tuning, where);
  require(detail::is_32bit_int(flags.dtype), where, "flags must be u32 or i32, got " + flags.describe());
  require(indices_out.dtype == DType::u32 && indices_out.numel() >= flags.numel(), where,
          "indices_out must be u32 with at least " + std::to_string(flags.numel()) + " elements, got " +
              indices_out.describe());
  require(uint64_t(flags.numel()) <= UINT32_MAX, where, "more than 2^32-1 elements: " + flags.describe());
  check_total(&count_out, where);
  require(!detail::overlaps(flags, indices_out) && !detail::overlaps(flags, count_out) &&
              !detail::overlaps(indices_out, count_out),
          where, "flags, indices_out and count_out must not overlap");
  const uint32_t n = uint32_t(flags.numel());
  if (n == 0) {
    rec.fill(count_out, 0);
    return;
  }
  scan_recursive(rec, where, flags, n, true, true, indices_out, &count_out, c);
}

}  // namespace esam::ops
