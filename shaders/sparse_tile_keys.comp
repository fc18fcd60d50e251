#version 450
// Tile plan of a kernel map, step 1: for output row o and part q of the kernel offsets (offsets
// q·part_volume .. q·part_volume + part_volume - 1), key[q·n_out + o] = (q << part_volume) | mask, where bit j
// of mask says that offset q·part_volume + j has an input. Sorting these keys groups the rows of each part
// by their mask, so that the rows of a tile of the convolution share most of their offsets
// (shaders/sparse_conv_tiles.comp).
layout(local_size_x_id = 0) in;

layout(binding = 0) uniform isamplerBuffer nbr;  // i32 [n_out, volume]
layout(std430, binding = 1) writeonly buffer Keys { uint keys[]; };  // [parts, n_out]

layout(push_constant) uniform Push {
  uint n_out, volume, part_volume, parts;
} p;

void main() {
  const uint id = gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * gl_WorkGroupSize.x;
  if (id >= p.n_out * p.parts) return;
  const uint q = id / p.n_out, o = id - q * p.n_out;
  const uint k0 = q * p.part_volume, k1 = min(k0 + p.part_volume, p.volume);
  uint mask = 0u;
  for (uint k = k0; k < k1; ++k)
    if (texelFetch(nbr, int(o * p.volume + k)).x >= 0) mask |= 1u << (k - k0);
  keys[id] = (q << p.part_volume) | mask;
}
