#pragma once
// Tile plans of kernel maps: the output rows of each part of the kernel offsets, sorted by the subset of
// the part's offsets they have, so that a tile of consecutive rows shares most offsets (the convolution
// then fetches each weight once per tile and keeps every row's sum in registers, see
// shaders/sparse_conv_tiles.comp). The plan only groups rows: the convolution's result does not depend on it.
#include <cstdint>

#include "esam/sparse/sparse_tensor.h"

namespace esam::sparse {

// The part size the map builders plan with: 8 for the K = 2 maps (one part), 0 (no plan) otherwise. On
// lavapipe the tile kernel beats the pair-list kernel on the stride-2 down- and up-sampling maps (few pairs
// per row: the pair-list kernel's read-modify-write per pair dominates there), but not on 3³ maps, even in
// three parts of 9 offsets whose mask-sorted tiles use ~90 % of their fetched rows (`esam bench spconv`:
// block8 77 ms against 55 ms), so 3³ maps keep the pair-list kernel.
uint32_t default_tile_part_volume(uint32_t volume);

// Records the plan of `map` with parts of `part_volume` offsets (1..28; 0 = no plan) into map.parts /
// part_volume / order, allocated in `arena`; map.neighbors must be written by then (in this recorder or
// before). Identity and empty maps get no plan. Only records. On CPU drivers, plans of at most `small_max`
// (rows × parts) entries and at most 4096 keys take a one-workgroup kernel (one dispatch, the same order),
// others and GPUs a key kernel and a radix argsort.
constexpr uint32_t kTilePlanSmallMax = 49152;
void plan_tiles(gpu::Recorder& rec, gpu::Arena& arena, KernelMap& map, uint32_t part_volume,
                uint32_t small_max = kTilePlanSmallMax);

}  // namespace esam::sparse
