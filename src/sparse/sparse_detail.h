#pragma once
// Internal helpers shared by the sparse ops (src/sparse/sparse_*.cpp): argument checks, 1-D dispatch,
// kernel-offset queries against a CoordHash and unique() over coordinate rows.
#include <cstdint>
#include <string>

#include "esam/gpu/context.h"
#include "esam/sparse/sparse_hash.h"
#include "esam/sparse/sparse_tensor.h"
#include "ops/flat_grid.h"

namespace esam::sparse::detail {

constexpr uint32_t kWorkgroup = 64;

// Checks that t is i32 [n, 4] and returns n.
uint32_t coord_rows(const gpu::Tensor& t, const char* where, const char* what);

// The first `rows` rows of t (outputs are allocated for an upper bound and cut once the count is known).
gpu::Tensor first_rows(gpu::Tensor t, int64_t rows);

// Records one invocation per element over n elements (no dispatch when n == 0).
template <class P>
void dispatch_1d(gpu::Recorder& rec, const std::string& shader, std::initializer_list<gpu::Arg> args, const P& push,
                 uint64_t n, const char* where, const gpu::SpecConstants& extra = {}) {
  if (n == 0) return;
  ops::detail::require_u32_elements(n, where, shader + " invocations");
  gpu::SpecConstants spec{{"local_size_x", kWorkgroup}};
  spec.insert(spec.end(), extra.begin(), extra.end());
  const auto g = ops::detail::flat_grid(ops::detail::ceil_div(n, kWorkgroup), where);
  rec.dispatch(rec.context().pipeline(shader, spec), args, push, g.x, g.y, 1, shader);
}

// out[e] = row of h.keys at queries[e], or -1. With `flags`, flags[e] = (out[e] == e), or with miss_flags
// flags[e] = (out[e] < 0).
void lookup_rows(gpu::Recorder& rec, const CoordHash& h, const gpu::Tensor& queries, const gpu::Tensor& out,
                 const gpu::Tensor* flags, const char* where, bool miss_flags = false);

// Distinct coordinates of `coords` (i32 [n, 4]) in order of first occurrence: writes
// unique_out[0..count) (i32 [>= n, 4]), inverse[i] = index of row i's coordinate (i32 [n]) and count
// (u32 [1]). Only records; the count is known after the batch has run.
void unique_coords(gpu::Recorder& rec, const gpu::Tensor& coords, const gpu::Tensor& unique_out,
                   const gpu::Tensor& inverse, const gpu::Tensor& count, const char* where);

// Reads element 0 of a u32 tensor; the work that writes it must have run (rec.run()) and nothing may
// have been recorded since when t is scratch memory.
uint32_t download_u32(gpu::Context& ctx, const gpu::Tensor& t);

bool is_pow2(uint32_t v);

}  // namespace esam::sparse::detail
