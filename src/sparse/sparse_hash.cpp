// Coordinate hash table (shaders/sparse_hash_insert.comp, sparse_hash_lookup.comp) and the helpers
// of src/sparse/sparse_detail.h built on it: coordinate lookups and unique().
#include "esam/sparse/sparse_hash.h"

#include <bit>

#include "esam/error.h"
#include "esam/ops/scan.h"
#include "ops/kernel_util.h"
#include "sparse/sparse_detail.h"

namespace esam::sparse {

using gpu::DType;
using gpu::Tensor;

namespace detail {

bool is_pow2(uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

uint32_t coord_rows(const Tensor& t, const char* where, const char* what) {
  require(t.dtype == DType::i32 && t.shape.size() == 2 && t.shape[1] == 4, where,
          std::string(what) + " must be i32 [n, 4] coordinates, got " + t.describe());
  require(t.shape[0] < (int64_t(1) << 30), where, std::string(what) + " has too many rows: " + t.describe());
  return uint32_t(t.shape[0]);
}

Tensor first_rows(Tensor t, int64_t rows) {
  t.shape[0] = rows;
  t.view.size = t.bytes();
  return t;
}

uint32_t download_u32(gpu::Context& ctx, const Tensor& t) {
  uint32_t v = 0;
  ctx.download(t, &v, 4);
  return v;
}

namespace {
struct LookupPush {
  uint32_t n, mask;
};
struct EmitPush {
  uint32_t n;
};
}  // namespace

void lookup_rows(gpu::Recorder& rec, const CoordHash& h, const Tensor& queries, const Tensor& out, const Tensor* flags,
                 const char* where, bool miss_flags) {
  const uint32_t nq = coord_rows(queries, where, "queries");
  require(out.dtype == DType::i32 && uint64_t(out.numel()) == nq, where,
          "the lookup output must be i32 with " + std::to_string(nq) + " elements, got " + out.describe());
  if (nq == 0) return;
  if (h.size() == 0) {  // nothing to find
    rec.fill(out, 0xFFFFFFFFu);
    if (flags) rec.fill(*flags, miss_flags ? 1u : 0u);
    return;
  }
  const Tensor dummy = flags ? *flags : rec.scratch(DType::u32, {1});
  dispatch_1d(rec, "sparse_hash_lookup",
              {gpu::in(h.keys, 4), gpu::in(h.table), gpu::in(queries, 4), gpu::out(out), gpu::out(dummy)},
              LookupPush{nq, h.capacity - 1}, nq, where,
              {{"WRITE_FLAGS", flags ? 1u : 0u}, {"MISS_FLAGS", miss_flags ? 1u : 0u}});
}

void unique_coords(gpu::Recorder& rec, const Tensor& coords, const Tensor& unique_out, const Tensor& inverse,
                   const Tensor& count, const char* where) {
  const uint32_t n = coord_rows(coords, where, "coords");
  require(unique_out.dtype == DType::i32 && unique_out.numel() >= int64_t(n) * 4, where,
          "unique output must be i32 with room for " + std::to_string(n) + " rows, got " + unique_out.describe());
  require(inverse.dtype == DType::i32 && inverse.numel() == n, where,
          "inverse must be i32 [" + std::to_string(n) + "], got " + inverse.describe());
  if (n == 0) {
    rec.fill(count, 0);
    return;
  }
  const CoordHash h = hash_build(rec, coords);
  const Tensor rep = rec.scratch(DType::i32, {n});
  const Tensor flags = rec.scratch(DType::u32, {n});
  lookup_rows(rec, h, coords, rep, &flags, where);
  const Tensor rank = rec.scratch(DType::u32, {n});
  ops::exclusive_scan_u32(rec, flags, rank, &count);
  dispatch_1d(rec, "sparse_unique_emit",
              {gpu::in(coords, 4), gpu::in(rep), gpu::in(rank), gpu::out(unique_out), gpu::out(inverse)}, EmitPush{n},
              n, where);
}

}  // namespace detail

namespace {
struct InsertPush {
  uint32_t n, mask;
};
}  // namespace

uint32_t hash_capacity(uint32_t n) {
  require(n <= (1u << 30), "hash_capacity", "too many keys: " + std::to_string(n));
  return std::bit_ceil(std::max(2 * n, 16u));
}

CoordHash hash_build(gpu::Recorder& rec, const Tensor& keys, uint32_t capacity, gpu::Arena* arena) {
  const char* where = "hash_build";
  const uint32_t n = detail::coord_rows(keys, where, "keys");
  if (capacity == 0) capacity = hash_capacity(n);
  require(detail::is_pow2(capacity), where, "capacity must be a power of two, got " + std::to_string(capacity));
  CoordHash h;
  h.keys = keys;
  h.capacity = capacity;
  h.table = arena ? arena->tensor(DType::u32, {capacity}) : rec.scratch(DType::u32, {capacity});
  h.overflow = arena ? arena->tensor(DType::u32, {1}) : rec.scratch(DType::u32, {1});
  rec.fill(h.table, 0xFFFFFFFFu);
  rec.fill(h.overflow, 0);
  detail::dispatch_1d(rec, "sparse_hash_insert", {gpu::in(keys, 4), gpu::inout(h.table), gpu::inout(h.overflow)},
                      InsertPush{n, capacity - 1}, n, where);
  return h;
}

uint32_t hash_overflow_count(gpu::Recorder& rec, const CoordHash& h) {
  rec.run();
  return detail::download_u32(rec.context(), h.overflow);
}

CoordHash hash_build_checked(gpu::Recorder& rec, gpu::Arena& arena, const Tensor& keys, uint32_t capacity) {
  for (;;) {
    CoordHash h = hash_build(rec, keys, capacity, &arena);
    if (hash_overflow_count(rec, h) == 0) return h;
    require(h.capacity < (1u << 31), "hash_build_checked", "the table cannot grow beyond 2^31 slots");
    capacity = h.capacity * 2;  // grow and rebuild (the old table stays unused in the arena)
  }
}

void hash_lookup(gpu::Recorder& rec, const CoordHash& h, const Tensor& queries, const Tensor& rows_out) {
  detail::lookup_rows(rec, h, queries, rows_out, nullptr, "hash_lookup");
}

}  // namespace esam::sparse
