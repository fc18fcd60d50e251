#version 450
// Online-merging similarity (docs/inference.md §7.4): C[m][k] = max(F_m · f_k × IoU(B_m, b_k), 0) × [label_m ==
// label_k]. IoU of axis-aligned boxes given as corners (x1, y1, z1, x2, y2, z2): overlap = Π max(0, min(x2) − max(x1)),
// union = V_m + V_k − overlap clamped below at 1e-6. One invocation per (m, k); features through RGBA32F
// (VEC4, D % 4 == 0) or R32F texels.
layout(local_size_x_id = 0) in;
layout(constant_id = 1) const bool VEC4 = true;
layout(constant_id = 2) const bool LABELS = false;

layout(binding = 0) uniform samplerBuffer prev_feats;   // [M, D]
layout(binding = 1) uniform samplerBuffer cur_feats;    // [K, D]
layout(binding = 2) uniform samplerBuffer prev_boxes;   // R32F [M, 6]
layout(binding = 3) uniform samplerBuffer cur_boxes;    // R32F [K, 6]
layout(binding = 4) uniform isamplerBuffer prev_labels; // [M] (LABELS)
layout(binding = 5) uniform isamplerBuffer cur_labels;  // [K] (LABELS)
layout(std430, binding = 6) writeonly buffer Out { float sim[]; };  // [M, K]

layout(push_constant) uniform Push { uint M, K, D; } p;

void main() {
  const uint k = gl_GlobalInvocationID.x, m = gl_GlobalInvocationID.y;
  if (k >= p.K || m >= p.M) return;
  float dotp = 0.0;
  if (VEC4) {
    const int D4 = int(p.D / 4u), a = int(m) * D4, b = int(k) * D4;
    vec4 acc = vec4(0.0);
    for (int d = 0; d < D4; ++d) acc = fma(texelFetch(prev_feats, a + d), texelFetch(cur_feats, b + d), acc);
    dotp = (acc.x + acc.y) + (acc.z + acc.w);
  } else {
    const int D = int(p.D), a = int(m) * D, b = int(k) * D;
    for (int d = 0; d < D; ++d) dotp = fma(texelFetch(prev_feats, a + d).x, texelFetch(cur_feats, b + d).x, dotp);
  }
  float overlap = 1.0, vm = 1.0, vk = 1.0;
  for (int ax = 0; ax < 3; ++ax) {
    const float m1 = texelFetch(prev_boxes, int(m) * 6 + ax).x, m2 = texelFetch(prev_boxes, int(m) * 6 + 3 + ax).x;
    const float k1 = texelFetch(cur_boxes, int(k) * 6 + ax).x, k2 = texelFetch(cur_boxes, int(k) * 6 + 3 + ax).x;
    overlap *= max(0.0, min(m2, k2) - max(m1, k1));
    vm *= m2 - m1;
    vk *= k2 - k1;
  }
  const float iou = overlap / max(vm + vk - overlap, 1e-6);
  float c = max(dotp * iou, 0.0);
  if (LABELS && texelFetch(prev_labels, int(m)).x != texelFetch(cur_labels, int(k)).x) c = 0.0;
  sim[m * p.K + k] = c;
}
