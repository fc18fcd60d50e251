#pragma once
// Tile plans of kernel maps: the output rows of each part of the kernel offsets, sorted by the subset of
// the part's offsets they have, so that a tile of consecutive rows shares most offsets (the convolution
// then fetches each weight once per tile and keeps every row's sum in registers, see
// shaders/sparse_conv_tiles.comp). The plan only groups rows: each output element still sums its present
// offsets in ascending k (an absent offset in a tile adds an exact zero), and the plan itself is deterministic.
#include <cstdint>

#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// Which maps the builders plan: the transposed (up-sampling) maps of at most kTilePlanMaxUpRows fine rows, one
// part of 8 offsets, whose convs run faster on the tile kernel (on lavapipe). Larger up-sampling maps run as
// fast on pair lists, so their plan would only cost; the down-sampling maps' plans cost more than they save,
// and the 3³ convs run slower on tiles, so those maps are not planned.
constexpr uint32_t kTilePlanMaxUpRows = 2048;

// Records the plan of `map` with parts of `part_volume` offsets (1..28; 0 = no plan) into map.parts /
// part_volume / order, allocated in `arena`; map.neighbors must be written by then (in this recorder or
// before). Identity and empty maps get no plan. Only records. On CPU drivers, plans of at most `small_max`
// (rows × parts) entries, at most 4096 keys and few enough loop iterations per lane (DeviceCaps::loop_budget) take a
// one-workgroup kernel (one dispatch, the same order), others and GPUs a key kernel and a radix argsort.
constexpr uint32_t kTilePlanSmallMax = 49152;
void plan_tiles(gpu::Recorder& rec, gpu::Arena& arena, KernelMap& map, uint32_t part_volume,
                uint32_t small_max = kTilePlanSmallMax);

}  // namespace esam::sparse
