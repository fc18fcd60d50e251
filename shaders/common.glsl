// Shared helpers for ESAM-VK compute shaders.
#ifndef ESAM_COMMON_GLSL
#define ESAM_COMMON_GLSL

// erfc(x) with fractional error < 1.2e-7 everywhere (Chebyshev fit, Numerical Recipes 6.2).
float esam_erfc(float x) {
  float z = abs(x);
  float t = 1.0 / (1.0 + 0.5 * z);
  float r = t * exp(-z * z - 1.26551223 +
                    t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806 +
                    t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277)))))))));
  return x >= 0.0 ? r : 2.0 - r;
}

// GELU with the exact erf form: 0.5·x·(1 + erf(x/√2)) = 0.5·x·erfc(−x/√2), no cancellation near 0.
float esam_gelu(float x) { return 0.5 * x * esam_erfc(-0.70710678118654752 * x); }

float esam_sigmoid(float x) { return 1.0 / (1.0 + exp(-x)); }

// Epilogue codes shared by the GEMM and convolution kernels.
const uint EPI_NONE = 0u;
const uint EPI_RELU = 1u;
const uint EPI_GELU = 2u;

float esam_epilogue(float v, uint epi) {
  if (epi == EPI_RELU) return max(v, 0.0);
  if (epi == EPI_GELU) return esam_gelu(v);
  return v;
}

#endif
