#version 450
// C[b] = epilogue(A[b] · B[b]ᵀ + bias): A is M×K, B is N×K (nn.Linear weight layout), C is M×N, all
// row-major with row strides lda/ldb/ldc and batch strides sa/sb/sc (elements).
// lavapipe design (shared/notes/lavapipe.md §4): A and B are read through texel buffers (RGBA32F when
// VEC4, i.e. K, strides and offsets are multiples of 4), no shared memory, TM rows × 4 columns of C per
// invocation in vec4 registers; the lanes of a workgroup span N so that they fetch the same A texels.
#include "common.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint TM = 16;
layout(constant_id = 2) const uint EPILOGUE = 0;
layout(constant_id = 3) const bool HAS_BIAS = false;
layout(constant_id = 4) const bool VEC4 = true;

layout(binding = 0) uniform samplerBuffer A;
layout(binding = 1) uniform samplerBuffer B;
layout(binding = 2) uniform samplerBuffer bias;
layout(std430, binding = 3) writeonly buffer Cbuf { float C[]; };

layout(push_constant) uniform Push {
  uint M, N, K;
  uint lda, ldb, ldc;
  uint a_off, b_off, c_off, bias_off;
  uint sa, sb, sc;
} p;

void main() {
  const uint n0 = gl_GlobalInvocationID.x * 4u;
  const uint m0 = gl_WorkGroupID.y * TM;
  const uint batch = gl_WorkGroupID.z;
  if (n0 >= p.N) return;

  int brow[4];
  for (uint j = 0u; j < 4u; ++j) brow[j] = int(p.b_off + batch * p.sb + min(n0 + j, p.N - 1u) * p.ldb);
  int arow[TM];
  for (uint i = 0u; i < TM; ++i) arow[i] = int(p.a_off + batch * p.sa + min(m0 + i, p.M - 1u) * p.lda);

  vec4 acc[TM];
  for (uint i = 0u; i < TM; ++i) acc[i] = vec4(0.0);

  if (VEC4) {
    for (uint j = 0u; j < 4u; ++j) brow[j] >>= 2;
    for (uint i = 0u; i < TM; ++i) arow[i] >>= 2;
    const int K4 = int(p.K >> 2);
    for (int k = 0; k < K4; ++k) {
      vec4 b0 = texelFetch(B, brow[0] + k), b1 = texelFetch(B, brow[1] + k);
      vec4 b2 = texelFetch(B, brow[2] + k), b3 = texelFetch(B, brow[3] + k);
      for (uint i = 0u; i < TM; ++i) {
        // 16 independent FMAs: column j of the 4x4 block accumulates a · b_j.
        vec4 a = texelFetch(A, arow[i] + k);
        vec4 c = acc[i];
        c = fma(vec4(a.x), vec4(b0.x, b1.x, b2.x, b3.x), c);
        c = fma(vec4(a.y), vec4(b0.y, b1.y, b2.y, b3.y), c);
        c = fma(vec4(a.z), vec4(b0.z, b1.z, b2.z, b3.z), c);
        c = fma(vec4(a.w), vec4(b0.w, b1.w, b2.w, b3.w), c);
        acc[i] = c;
      }
    }
  } else {
    const int K = int(p.K);
    for (int k = 0; k < K; ++k) {
      vec4 b = vec4(texelFetch(B, brow[0] + k).x, texelFetch(B, brow[1] + k).x, texelFetch(B, brow[2] + k).x,
                    texelFetch(B, brow[3] + k).x);
      for (uint i = 0u; i < TM; ++i) acc[i] = fma(vec4(texelFetch(A, arow[i] + k).x), b, acc[i]);
    }
  }

  vec4 bv = vec4(0.0);
  if (HAS_BIAS) {
    for (uint j = 0u; j < 4u; ++j) bv[j] = texelFetch(bias, int(p.bias_off + min(n0 + j, p.N - 1u))).x;
  }
  const uint cbase = p.c_off + batch * p.sc;
  for (uint i = 0u; i < TM; ++i) {
    const uint m = m0 + i;
    if (m >= p.M) break;
    vec4 v = acc[i] + bv;
    for (uint j = 0u; j < 4u; ++j)
      if (n0 + j < p.N) C[cbase + m * p.ldc + n0 + j] = esam_epilogue(v[j], EPILOGUE);
  }
}
