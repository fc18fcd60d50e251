// The sort key of tile-plan entry id = q · n_out + o (row o, part q of the kernel offsets, offsets
// q·part_volume .. q·part_volume + part_volume - 1): (q << part_volume) | mask, where bit j of mask says that
// offset q·part_volume + j has an input. Shared by sparse_tile_keys.comp and sparse_tile_plan_small.comp;
// the including shader declares `nbr` (isamplerBuffer, i32 [n_out, volume]) and the push constant block `p`
// (n_out, volume, part_volume).
uint tile_key(uint id) {
  const uint q = id / p.n_out, o = id - q * p.n_out;
  const uint k0 = q * p.part_volume, k1 = min(k0 + p.part_volume, p.volume);
  uint mask = 0u;
  for (uint k = k0; k < k1; ++k)
    if (texelFetch(nbr, int(o * p.volume + k)).x >= 0) mask |= 1u << (k - k0);
  return (q << p.part_volume) | mask;
}
