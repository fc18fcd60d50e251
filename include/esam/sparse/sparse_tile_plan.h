#pragma once
// Tile plans of kernel maps: the output rows of each part of the kernel offsets, sorted by the subset of
// the part's offsets they have, so that a tile of consecutive rows shares most offsets (the convolution
// then fetches each weight once per tile and keeps every row's sum in registers, see
// shaders/sparse_conv_tiles.comp). The plan only groups rows: each output element still sums its present
// offsets in ascending k (an absent offset in a tile adds an exact zero), and the plan itself is deterministic.
#include <cstdint>

#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// Which maps the builders plan (measured with `esam bench spconv` on lavapipe, the same binary with and
// without plans): the transposed (up-sampling) maps of at most kTilePlanMaxUpRows fine rows, one part of 8
// offsets. Their convs ran 11-20 % faster on the tile kernel (convtr4p16s2, convtr5p8s2, 392 and 1,305 rows);
// at 4,171 and 10,370 rows they ran as fast as on pair lists while the plan's one-workgroup sort cost up to
// 0.85 ms. The down-sampling convs gained 5-15 %, but their plan then cost more than the gain (30-45 % of
// the conv instead of 15-27 %), and the 3³ convs ran slower on tiles even in parts of 9 offsets whose
// mask-sorted tiles use ~90 % of their fetched rows (block8 77 ms against 55 ms), so those maps are not planned.
constexpr uint32_t kTilePlanMaxUpRows = 2048;

// Records the plan of `map` with parts of `part_volume` offsets (1..28; 0 = no plan) into map.parts /
// part_volume / order, allocated in `arena`; map.neighbors must be written by then (in this recorder or
// before). Identity and empty maps get no plan. Only records. On CPU drivers, plans of at most `small_max`
// (rows × parts) entries, at most 4096 keys and few enough loop iterations per lane for llvmpipe take a
// one-workgroup kernel (one dispatch, the same order), others and GPUs a key kernel and a radix argsort.
constexpr uint32_t kTilePlanSmallMax = 49152;
void plan_tiles(gpu::Recorder& rec, gpu::Arena& arena, KernelMap& map, uint32_t part_volume,
                uint32_t small_max = kTilePlanSmallMax);

}  // namespace esam::sparse
