#version 450
// C[b] = epilogue(A[b] · B[b]ᵀ + bias): A is M×K, B is N×K (nn.Linear weight layout), C is M×N, all
// row-major with row strides lda/ldb/ldc and batch strides sa/sb/sc (elements).
// lavapipe design (shared/notes/lavapipe.md §4): A and B are read through texel buffers (RGBA32F when
// VEC4, i.e. K, strides and offsets are multiples of 4), no shared memory, TM rows × 4·TN4 columns of C
// per invocation in vec4 registers; the lanes of a workgroup span N so that they fetch the same A texels.
#extension GL_EXT_control_flow_attributes : require
#include "common.glsl"

layout(local_size_x_id = 0) in;
layout(constant_id = 1) const uint TM = 16;   // rows per invocation
layout(constant_id = 2) const uint EPILOGUE = 0;
layout(constant_id = 3) const bool HAS_BIAS = false;
layout(constant_id = 4) const bool VEC4 = true;
layout(constant_id = 5) const uint TN4 = 1;   // groups of 4 columns per invocation
// Lanes span M instead of N (for N of a few columns, where lanes along N would idle): the grid's x
// counts row blocks of the workgroup and its y column blocks of one invocation.
layout(constant_id = 6) const bool LANES_ON_M = false;
const uint TN = 4u * TN4;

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
  const uint n0 = (LANES_ON_M ? gl_WorkGroupID.y : gl_GlobalInvocationID.x) * TN;
  const uint m0 = (LANES_ON_M ? gl_GlobalInvocationID.x : gl_WorkGroupID.y) * TM;
  const uint batch = gl_WorkGroupID.z;
  if (n0 >= p.N || m0 >= p.M) return;

  // Out-of-range rows and columns are clamped for reading and skipped for writing.
  int brow[TN];
  [[unroll]] for (uint j = 0u; j < TN; ++j) brow[j] = int(p.b_off + batch * p.sb + min(n0 + j, p.N - 1u) * p.ldb);
  int arow[TM];
  [[unroll]] for (uint i = 0u; i < TM; ++i) arow[i] = int(p.a_off + batch * p.sa + min(m0 + i, p.M - 1u) * p.lda);

  vec4 acc[TM * TN4];  // acc[i * TN4 + g] holds C[m0 + i][n0 + 4g .. n0 + 4g + 3]
  [[unroll]] for (uint i = 0u; i < TM * TN4; ++i) acc[i] = vec4(0.0);

  if (VEC4) {
    [[unroll]] for (uint j = 0u; j < TN; ++j) brow[j] >>= 2;
    [[unroll]] for (uint i = 0u; i < TM; ++i) arow[i] >>= 2;
    const int K4 = int(p.K >> 2);
    for (int k = 0; k < K4; ++k) {
      vec4 b[TN];
      [[unroll]] for (uint j = 0u; j < TN; ++j) b[j] = texelFetch(B, brow[j] + k);
      [[unroll]] for (uint i = 0u; i < TM; ++i) {
        vec4 a = texelFetch(A, arow[i] + k);
        [[unroll]] for (uint g = 0u; g < TN4; ++g) {
          // 16 independent FMAs: column j of the 4x4 block accumulates a · b_j.
          vec4 c = acc[i * TN4 + g];
          c = fma(vec4(a.x), vec4(b[4u * g].x, b[4u * g + 1u].x, b[4u * g + 2u].x, b[4u * g + 3u].x), c);
          c = fma(vec4(a.y), vec4(b[4u * g].y, b[4u * g + 1u].y, b[4u * g + 2u].y, b[4u * g + 3u].y), c);
          c = fma(vec4(a.z), vec4(b[4u * g].z, b[4u * g + 1u].z, b[4u * g + 2u].z, b[4u * g + 3u].z), c);
          c = fma(vec4(a.w), vec4(b[4u * g].w, b[4u * g + 1u].w, b[4u * g + 2u].w, b[4u * g + 3u].w), c);
          acc[i * TN4 + g] = c;
        }
      }
    }
  } else {
    const int K = int(p.K);
    for (int k = 0; k < K; ++k) {
      vec4 b[TN4];
      [[unroll]] for (uint g = 0u; g < TN4; ++g)
        b[g] = vec4(texelFetch(B, brow[4u * g] + k).x, texelFetch(B, brow[4u * g + 1u] + k).x,
                    texelFetch(B, brow[4u * g + 2u] + k).x, texelFetch(B, brow[4u * g + 3u] + k).x);
      [[unroll]] for (uint i = 0u; i < TM; ++i) {
        vec4 a = vec4(texelFetch(A, arow[i] + k).x);
        [[unroll]] for (uint g = 0u; g < TN4; ++g) acc[i * TN4 + g] = fma(a, b[g], acc[i * TN4 + g]);
      }
    }
  }

  float bv[TN];
  [[unroll]] for (uint j = 0u; j < TN; ++j) bv[j] = HAS_BIAS ? texelFetch(bias, int(p.bias_off + min(n0 + j, p.N - 1u))).x : 0.0;
  const uint cbase = p.c_off + batch * p.sc;
  [[unroll]] for (uint i = 0u; i < TM; ++i) {
    const uint m = m0 + i;
    if (m >= p.M) break;
    [[unroll]] for (uint j = 0u; j < TN; ++j)
      if (n0 + j < p.N) C[cbase + m * p.ldc + n0 + j] = esam_epilogue(acc[i * TN4 + j / 4u][j % 4u] + bv[j], EPILOGUE);
  }
}
