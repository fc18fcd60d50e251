#version 450
// Attention mask of a prediction head (docs/inference.md §5.2): blocked[r, c] = sigmoid(L[r, c]) < 0.5, and a row whose
// entries are all blocked is unblocked entirely. One invocation per row: a first pass looks for an
// unblocked entry, the second writes (1 = blocked). Rows are at most a few ten thousand entries, within
// the CPU drivers' loop limit per invocation (DeviceCaps::loop_budget, checked on the host).
layout(local_size_x_id = 0) in;
#include "flat_grid.glsl"
#include "common.glsl"

layout(binding = 0) uniform samplerBuffer Logits;  // [R, C]
layout(std430, binding = 1) writeonly buffer Out { uint blocked[]; };  // [R, C]

layout(push_constant) uniform Push { uint R, C; } p;

void main() {
  const uint r = esam_flat_invocation();
  if (r >= p.R) return;
  const uint base = r * p.C;
  bool any_open = false;
  for (uint c = 0u; c < p.C && !any_open; ++c) any_open = !(esam_sigmoid(texelFetch(Logits, int(base + c)).x) < 0.5);
  for (uint c = 0u; c < p.C; ++c)
    blocked[base + c] = (any_open && esam_sigmoid(texelFetch(Logits, int(base + c)).x) < 0.5) ? 1u : 0u;
}
