#pragma once
// Exact GPU hash table over integer voxel coordinates (open addressing, linear probing, power-of-two
// capacity). The table stores u32 row indices into the key array being inserted (i32 [n, 4], already in
// device memory), so lookups compare the full (x, y, z) of the stored row: keys are never lossy.
// Duplicate coordinates resolve deterministically to their smallest row.
//
// Coordinates: any i32 values are hashed and compared exactly; the sparse ops built on the table
// (down-sampling, kernel offsets) need |x|, |y|, |z| < 2^30 to stay free of overflow, and voxelize()
// accepts the documented range [-2^20, 2^20] per axis (checked there).
#include <cstdint>

#include "esam/gpu/recorder.h"

namespace esam::sparse {

struct CoordHash {
  gpu::Tensor keys;      // i32 [n, 4]: the inserted rows (referenced, not copied: keep it alive)
  gpu::Tensor table;     // u32 [capacity]: a row of keys or 0xFFFFFFFF
  gpu::Tensor overflow;  // u32 [1]: rows that found no free slot (0 unless the capacity is below n)
  uint32_t capacity = 0;
  uint32_t size() const { return keys.shape.empty() ? 0u : uint32_t(keys.shape[0]); }
};

// The capacity used when none is given: the smallest power of two >= max(2n, 16). With a capacity
// above the number of keys an insert always finds a slot (probing visits every slot), so the host-level
// ops built on it cannot overflow.
uint32_t hash_capacity(uint32_t n);

// Records the build of a table over the rows of `keys` (i32 [n, 4]). capacity 0 picks hash_capacity(n);
// otherwise it must be a power of two (a capacity below n is allowed and overflows: see `overflow`).
// The table lives in `arena`, or in the recorder's scratch (valid for this batch) without one.
CoordHash hash_build(gpu::Recorder& rec, const gpu::Tensor& keys, uint32_t capacity = 0, gpu::Arena* arena = nullptr);

// Builds like hash_build in `arena`, then submits the recorder, waits and reads the overflow counter;
// on overflow it doubles the capacity and retries. The returned table holds every key.
CoordHash hash_build_checked(gpu::Recorder& rec, gpu::Arena& arena, const gpu::Tensor& keys, uint32_t capacity = 0);

// Records rows_out[i] = row of h.keys with the coordinate of queries[i] (i32 [m, 4]), or -1.
// rows_out: i32 with m elements.
void hash_lookup(gpu::Recorder& rec, const CoordHash& h, const gpu::Tensor& queries, const gpu::Tensor& rows_out);

// Submits the recorder, waits and returns the overflow counter of h.
uint32_t hash_overflow_count(gpu::Recorder& rec, const CoordHash& h);

}  // namespace esam::sparse
