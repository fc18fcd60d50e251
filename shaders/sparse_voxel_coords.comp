#version 450
// Voxel coordinates of points (docs/inference.md §3.1): c = floor(x * inv) per axis in float32, exactly as
// MinkowskiEngine's collation (x * 50.0f for 2 cm; a true floor, so negatives round toward -inf).
// Coordinates outside [-2^20, 2^20] (and NaN/inf points) set err[0]. See src/sparse/sparse_voxelize.cpp.
layout(local_size_x_id = 0) in;  // before the includes: they read gl_WorkGroupSize
#include "flat_grid.glsl"

layout(binding = 0) uniform samplerBuffer Points;  // R32F [n * 3]
layout(std430, binding = 1) writeonly buffer Coords { ivec4 coords[]; };
layout(std430, binding = 2) buffer Err { uint err[]; };

layout(push_constant) uniform Push {
  uint n;
  float inv;  // float32(1 / voxel_size)
} p;

void main() {
  const uint i = esam_flat_invocation();
  if (i >= p.n) return;
  precise vec3 v;
  v.x = texelFetch(Points, int(3u * i)).x * p.inv;
  v.y = texelFetch(Points, int(3u * i + 1u)).x * p.inv;
  v.z = texelFetch(Points, int(3u * i + 2u)).x * p.inv;
  const vec3 f = floor(v);
  const float lim = 1048576.0;  // 2^20
  if (!all(greaterThanEqual(f, vec3(-lim))) || !all(lessThanEqual(f, vec3(lim)))) {
    atomicOr(err[0], 1u);
    coords[i] = ivec4(0);
    return;
  }
  coords[i] = ivec4(ivec3(f), 0);
}
