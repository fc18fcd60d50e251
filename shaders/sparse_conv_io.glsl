// Column-block reads and writes and the fused epilogue shared by the sparse convolution kernels. The including
// shader declares VEC_OUT, AFFINE, RESIDUAL, RELU, TN4, TN, the push constant block `p` (with p.cout), the
// column tables col4[TN4] / col[TN], the scale / shift / residual texel buffers and the output buffer O4.

// v[n0 + 4g .. n0 + 4g + 3] of row r of a [rows, Cout] tensor read through a texel buffer.
vec4 row_cols(samplerBuffer t, int r, uint g) {
  if (VEC_OUT) return texelFetch(t, r * int(p.cout >> 2) + col4[g]);
  const int b = r * int(p.cout);
  return vec4(texelFetch(t, b + col[4u * g]).x, texelFetch(t, b + col[4u * g + 1u]).x,
              texelFetch(t, b + col[4u * g + 2u]).x, texelFetch(t, b + col[4u * g + 3u]).x);
}

// Output row m, column group g (valid columns only when Cout % 4 != 0).
vec4 load_out(uint m, uint n0, uint g) {
  if (VEC_OUT) return O4[m * (p.cout >> 2) + uint(col4[g])];
  vec4 v = vec4(0.0);
  [[unroll]] for (uint q = 0u; q < 4u; ++q) {
    const uint e = m * p.cout + n0 + 4u * g + q;
    if (n0 + 4u * g + q < p.cout) v[q] = O4[e >> 2u][e & 3u];
  }
  return v;
}

void store_out(uint m, uint n0, uint g, vec4 v) {
  if (VEC_OUT) {
    if (n0 + 4u * g < p.cout) O4[m * (p.cout >> 2) + uint(col4[g])] = v;
    return;
  }
  [[unroll]] for (uint q = 0u; q < 4u; ++q) {
    const uint e = m * p.cout + n0 + 4u * g + q;
    if (n0 + 4u * g + q < p.cout) O4[e >> 2u][e & 3u] = v[q];
  }
}

// The epilogue's per-column affine (eval-mode BatchNorm folded): load_affine() once per invocation, after
// the column tables are set; epilogue(v, m, g) then gives relu?(v · scale + shift + residual[m]) of group g.
vec4 affine_scale[TN4], affine_shift[TN4];

void load_affine() {
  [[unroll]] for (uint g = 0u; g < TN4; ++g) {
    affine_scale[g] = AFFINE ? row_cols(scale, 0, g) : vec4(1.0);
    affine_shift[g] = AFFINE ? row_cols(shift, 0, g) : vec4(0.0);
  }
}

vec4 epilogue(vec4 v, uint m, uint g) {
  if (AFFINE) v = v * affine_scale[g] + affine_shift[g];
  if (RESIDUAL) v += row_cols(residual, int(m), g);
  if (RELU) v = max(v, vec4(0.0));
  return v;
}
