// Radix sort: per 4-bit digit, radix_count fills the digit-major count matrix [radix][chunks], the
// exclusive scan turns it into output offsets, and radix_scatter moves every chunk's elements in order.
// Passes ping-pong through scratch so that the last one writes keys_out/values_out.
#include "esam/ops/sort.h"

#include <algorithm>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "esam/ops/scan.h"
#include "ops/flat_grid.h"
#include "ops/kernel_util.h"

namespace esam::ops {

using gpu::DType;
using gpu::Tensor;

namespace {

struct RadixPush {
  uint32_t n, shift, mask, chunks;
};
constexpr uint32_t kWorkgroup = 64;  // no barriers in these kernels, so a wide workgroup costs nothing
constexpr uint32_t kChunkVecs = 16;  // 64 keys per invocation: fewer count-matrix stores per key
constexpr uint32_t kChunk = 4 * kChunkVecs;

// The first n elements of t as a tensor of their own (for the per-pass count matrix).
Tensor prefix_of(const Tensor& t, int64_t n) {
  Tensor r = t;
  r.shape = {n};
  r.view.size = uint64_t(n) * gpu::dtype_size(t.dtype);
  return r;
}

void sort_impl(gpu::Recorder& rec, const char* where, const Tensor& keys_in, const Tensor* values_in,
               const Tensor& keys_out, const Tensor& values_out, uint32_t key_bits) {
  require(keys_in.dtype == DType::u32 && keys_out.dtype == DType::u32, where,
          "keys must be u32, got " + keys_in.describe() + " -> " + keys_out.describe());
  require(gpu::dtype_size(values_out.dtype) == 4 && (!values_in || gpu::dtype_size(values_in->dtype) == 4), where,
          "values must have a 32-bit dtype, got " + values_out.describe());
  const int64_t n = keys_in.numel();
  require(keys_out.numel() == n && values_out.numel() == n && (!values_in || values_in->numel() == n), where,
          "keys and values differ in size: " + keys_in.describe() + ", " + keys_out.describe() + ", " +
              values_out.describe() + (values_in ? ", " + values_in->describe() : ""));
  require(key_bits <= 32, where, "key_bits must be in [0, 32], got " + std::to_string(key_bits));
  require(uint64_t(n) <= UINT32_MAX, where, "more than 2^32-1 elements: " + keys_in.describe());
  for (const Tensor* o : {&keys_out, &values_out}) {
    require(!detail::overlaps(*o, keys_in) && (!values_in || !detail::overlaps(*o, *values_in)), where,
            "outputs must not overlap the inputs");
  }
  require(!detail::overlaps(keys_out, values_out), where, "keys_out and values_out must not overlap");
  if (n == 0) return;

  auto& ctx = rec.context();
  const uint32_t chunks = uint32_t((uint64_t(n) + kChunk - 1) / kChunk);
  const detail::Grid grid = detail::flat_grid((uint64_t(chunks) + kWorkgroup - 1) / kWorkgroup, where);
  const uint32_t passes = key_bits == 0 ? 1 : (key_bits + 3) / 4;  // key_bits = 0: one stable copy
  const Tensor counts = rec.scratch(DType::u32, {int64_t(16) * chunks});
  const Tensor offsets = rec.scratch(DType::u32, {int64_t(16) * chunks});
  Tensor tmp_keys, tmp_values;
  if (passes > 1) {
    tmp_keys = rec.scratch(DType::u32, {n});
    tmp_values = rec.scratch(DType::u32, {n});
  }
  auto& count = ctx.pipeline("radix_count", {{"local_size_x", kWorkgroup}, {"VECS", kChunkVecs}});
  const Tensor* src_k = &keys_in;
  const Tensor* src_v = values_in ? values_in : &keys_in;  // bound but unread in the identity-payload pass
  for (uint32_t pass = 0; pass < passes; ++pass) {
    // The last pass writes the outputs; going backwards, the destinations alternate with scratch.
    const bool to_out = (passes - 1 - pass) % 2 == 0;
    const Tensor& dst_k = to_out ? keys_out : tmp_keys;
    const Tensor& dst_v = to_out ? values_out : tmp_values;
    const uint32_t shift = 4 * pass, bits = std::min(4u, key_bits - std::min(key_bits, shift));
    const uint32_t mask = (1u << bits) - 1u;
    const RadixPush push{uint32_t(n), shift, mask, chunks};
    const Tensor cnt = prefix_of(counts, int64_t(mask + 1) * chunks);
    const Tensor off = prefix_of(offsets, int64_t(mask + 1) * chunks);
    rec.dispatch(count, {gpu::in(*src_k, 4), gpu::out(cnt)}, push, grid.x, grid.y, 1, "radix_count");
    exclusive_scan_u32(rec, cnt, off, nullptr);
    const bool iota = pass == 0 && !values_in;
    auto& scatter =
        ctx.pipeline("radix_scatter", {{"local_size_x", kWorkgroup}, {"VECS", kChunkVecs}, {"IOTA", iota ? 1u : 0u}});
    rec.dispatch(scatter, {gpu::in(*src_k, 4), gpu::in(*src_v, 4), gpu::in(off), gpu::out(dst_k), gpu::out(dst_v)},
                 push, grid.x, grid.y, 1, "radix_scatter");
    src_k = &dst_k;
    src_v = &dst_v;
  }
}

}  // namespace

void radix_sort_u32(gpu::Recorder& rec, const Tensor& keys_in, const Tensor& values_in, const Tensor& keys_out,
                    const Tensor& values_out, uint32_t key_bits) {
  sort_impl(rec, "radix_sort_u32", keys_in, &values_in, keys_out, values_out, key_bits);
}

void argsort_u32(gpu::Recorder& rec, const Tensor& keys_in, const Tensor& keys_out, const Tensor& indices_out,
                 uint32_t key_bits) {
  require(indices_out.dtype == DType::u32, "argsort_u32", "indices_out must be u32, got " + indices_out.describe());
  sort_impl(rec, "argsort_u32", keys_in, nullptr, keys_out, indices_out, key_bits);
}

}  // namespace esam::ops
