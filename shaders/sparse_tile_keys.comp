#version 450
// Tile plan of a kernel map, step 1: the key of every (part, row) entry (sparse_tile_key.glsl). Sorting
// these keys groups the rows of each part by their offset mask, so that the rows of a tile of the convolution
// share most of their offsets (shaders/sparse_conv_tiles.comp).
layout(local_size_x_id = 0) in;

layout(binding = 0) uniform isamplerBuffer nbr;  // i32 [n_out, volume]
layout(std430, binding = 1) writeonly buffer Keys { uint keys[]; };  // [parts, n_out]

layout(push_constant) uniform Push {
  uint n_out, volume, part_volume, parts;
} p;

#include "sparse_tile_key.glsl"

void main() {
  const uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  if (id >= p.n_out * p.parts) return;
  keys[id] = tile_key(id);
}
