// Row-cooperative kernels over [rows, C]: a workgroup of WG invocations handles WG / LANES rows, the
// LANES lanes of a row are contiguous invocations; lane l owns the row's units l, l + LANES, ... (a unit
// is one element, or one RGBA texel of 4 elements). Partial results meet in shared memory in a fixed
// tree order: deterministic, no subgroup operations, so the result does not depend on the subgroup size.
// Before including: layout(local_size_x_id = 0) in; LANES is specialization constant 1 (a power of two
// dividing WG). Every invocation must call the reductions (they contain barriers): invocations past the
// last row skip their loads but never return early.
#ifndef ESAM_ROWS_GLSL
#define ESAM_ROWS_GLSL

#include "flat_grid.glsl"

layout(constant_id = 1) const uint LANES = 1u;

// Fixed capacity instead of gl_WorkGroupSize.x: a shared array sized by a specialization constant is a
// reported lavapipe (Mesa 22.3) trouble spot. ops::detail::kRowWorkgroup must not exceed it.
const uint ESAM_ROWS_MAX_WG = 256u;
shared float esam_rows_f[ESAM_ROWS_MAX_WG];
shared uint esam_rows_u[ESAM_ROWS_MAX_WG];

uint esam_row_lane() { return gl_LocalInvocationID.x & (LANES - 1u); }

// Row handled by this invocation (may be >= rows in the last workgroups).
uint esam_row() { return esam_flat_group() * (gl_WorkGroupSize.x / LANES) + gl_LocalInvocationID.x / LANES; }

// NaN-propagating max: once a NaN is seen it wins (GLSL max() leaves NaN undefined).
float esam_max_nan(float a, float b) { return (isnan(b) || b > a) ? b : a; }

float esam_row_sum(float v) {
  if (LANES == 1u) return v;
  const uint li = gl_LocalInvocationID.x, lane = esam_row_lane();
  esam_rows_f[li] = v;
  barrier();
  for (uint s = LANES >> 1; s > 0u; s >>= 1) {
    if (lane < s) esam_rows_f[li] += esam_rows_f[li + s];
    barrier();
  }
  const float r = esam_rows_f[li - lane];
  barrier();  // the array is reused by the next reduction
  return r;
}

float esam_row_max(float v) {
  if (LANES == 1u) return v;
  const uint li = gl_LocalInvocationID.x, lane = esam_row_lane();
  esam_rows_f[li] = v;
  barrier();
  for (uint s = LANES >> 1; s > 0u; s >>= 1) {
    if (lane < s) esam_rows_f[li] = esam_max_nan(esam_rows_f[li], esam_rows_f[li + s]);
    barrier();
  }
  const float r = esam_rows_f[li - lane];
  barrier();
  return r;
}

// Does (vb, ib) beat (va, ia) for "first index of the maximum, NaN counts as the maximum"?
bool esam_argmax_takes(float va, uint ia, float vb, uint ib) {
  const bool na = isnan(va), nb = isnan(vb);
  if (na || nb) return nb && (!na || ib < ia);
  return vb > va || (vb == va && ib < ia);
}

// Combines (value, index) pairs of a row; returns the winning index.
uint esam_row_argmax(float v, uint idx) {
  if (LANES == 1u) return idx;
  const uint li = gl_LocalInvocationID.x, lane = esam_row_lane();
  esam_rows_f[li] = v;
  esam_rows_u[li] = idx;
  barrier();
  for (uint s = LANES >> 1; s > 0u; s >>= 1) {
    if (lane < s && esam_argmax_takes(esam_rows_f[li], esam_rows_u[li], esam_rows_f[li + s], esam_rows_u[li + s])) {
      esam_rows_f[li] = esam_rows_f[li + s];
      esam_rows_u[li] = esam_rows_u[li + s];
    }
    barrier();
  }
  const uint r = esam_rows_u[li - lane];
  barrier();
  return r;
}

// TwoSum (Knuth): s + e == a + b exactly. `precise` forbids the algebraic shortcuts that would fold e to 0.
void esam_two_sum(float a, float b, out float s, out float e) {
  precise float t = a + b;
  precise float bv = t - a;
  precise float err = (a - (t - bv)) + (b - bv);
  s = t;
  e = err;
}

// Compensated row sum of (sum, compensation) pairs: TwoSum at every tree level, so the error is about one
// rounding of the true sum plus O(C·eps²)·Σ|x|, i.e. it survives heavy cancellation. A non-finite sum is returned as is (the
// compensation is NaN once an infinity went through TwoSum).
float esam_row_sum_compensated(float s, float c) {
  if (LANES > 1u) {
    const uint li = gl_LocalInvocationID.x, lane = esam_row_lane();
    esam_rows_f[li] = s;
    esam_rows_u[li] = floatBitsToUint(c);
    barrier();
    for (uint w = LANES >> 1; w > 0u; w >>= 1) {
      if (lane < w) {
        float t, e;
        esam_two_sum(esam_rows_f[li], esam_rows_f[li + w], t, e);
        esam_rows_f[li] = t;
        esam_rows_u[li] = floatBitsToUint(uintBitsToFloat(esam_rows_u[li]) + uintBitsToFloat(esam_rows_u[li + w]) + e);
      }
      barrier();
    }
    s = esam_rows_f[li - lane];
    c = uintBitsToFloat(esam_rows_u[li - lane]);
    barrier();
  }
  return isinf(s) || isnan(s) ? s : s + c;
}

#endif
