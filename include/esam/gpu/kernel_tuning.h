#pragma once
// Developer overrides of the kernels' register blocks and code paths (docs/tuning.md lists each with its
// ESAM_* variable). The defaults are what the library ships with; for the fields that default to 0, 0 means
// "chosen automatically".
#include <cstdint>

namespace esam::gpu {

struct KernelTuning {
  // Dense GEMM register block (src/ops/gemm.cpp).
  uint32_t gemm_lanes = 0;  // lanes per workgroup
  uint32_t gemm_rows = 0;   // rows of C per invocation
  uint32_t gemm_col4 = 0;   // groups of 4 columns of C per invocation

  // Sparse convolution register block (src/sparse/sparse_conv.cpp).
  uint32_t spconv_pool = 0;          // output rows per invocation (P), fixed
  uint32_t spconv_pool_start = 0;    // largest automatic pool
  uint32_t spconv_slots = 0;         // pairs per register block (S); 0: 12, fewer for small pools
  uint32_t spconv_col4 = 0;          // 4-column groups per invocation (TN4)
  uint32_t spconv_lanes = 16;        // most lanes along Cout per workgroup
  uint32_t spconv_unroll = 0;        // 4-channel steps per Cin loop iteration
  uint32_t spconv_wg_rows = 1;       // row pools per workgroup
  uint32_t spconv_min_groups = 0;    // keep at least this many workgroups
  uint32_t spconv_rest = 4;          // pairs per group after the whole groups of S
  uint32_t spconv_tile = 12;         // rows per tile (maps with a tile plan)
  uint32_t spconv_rows_max_cin = 4;  // the row kernel takes convs of at most this many input channels
  uint32_t spconv_rows_r = 0;        // rows per lane of the row kernel
  // Sparse convolution code paths: each flag turns one specialisation off.
  bool spconv_no_plan = false;           // maps with a tile plan take the pair-list kernel
  bool spconv_no_single = false;         // one-pair-per-row maps accumulate like the others
  bool spconv_no_out_texel = false;      // CPU drivers read partial sums through the SSBO too
  bool spconv_no_own_lists = false;      // CPU drivers build pair lists in a pre-pass too
  bool spconv_no_subgroup_sync = false;  // a conv that builds its own lists meets at barrier()

  // Query rows per attention invocation of the decoder (1..4; other values give 4).
  uint32_t attention_query_block = 4;
};

}  // namespace esam::gpu
