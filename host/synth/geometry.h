#pragma once
// Small double-precision 3-vector and rigid-pose helpers for the scene generator.
#include <algorithm>
#include <cmath>

#include "io/rgbd.h"

namespace esam::synth {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  double& operator[](int i) { return i == 0 ? x : i == 1 ? y : z; }
  double operator[](int i) const { return i == 0 ? x : i == 1 ? y : z; }
};

inline Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline Vec3 operator*(Vec3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
inline Vec3 operator*(double s, Vec3 a) { return a * s; }
inline Vec3 mul(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
inline double dot(Vec3 a, Vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline Vec3 cross(Vec3 a, Vec3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
inline double length(Vec3 a) { return std::sqrt(dot(a, a)); }
inline Vec3 normalize(Vec3 a) { return a * (1.0 / length(a)); }
inline Vec3 vmin(Vec3 a, Vec3 b) { return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)}; }
inline Vec3 vmax(Vec3 a, Vec3 b) { return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)}; }
inline Vec3 lerp(Vec3 a, Vec3 b, double t) { return a + (b - a) * t; }

struct Aabb {
  Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
  void add(Vec3 p) { lo = vmin(lo, p), hi = vmax(hi, p); }
  void add(const Aabb& b) { lo = vmin(lo, b.lo), hi = vmax(hi, b.hi); }
  bool contains(Vec3 p, double pad = 0) const {
    return p.x >= lo.x - pad && p.x <= hi.x + pad && p.y >= lo.y - pad && p.y <= hi.y + pad && p.z >= lo.z - pad &&
           p.z <= hi.z + pad;
  }
};

// Slab test: does the ray o + t·d, t in [t0, t1], touch the box? inv = 1/d per axis (may be ±inf).
inline bool ray_hits_aabb(const Aabb& b, Vec3 o, Vec3 inv, double t0, double t1) {
  for (int a = 0; a < 3; ++a) {
    double ta = (b.lo[a] - o[a]) * inv[a], tb = (b.hi[a] - o[a]) * inv[a];
    if (ta > tb) std::swap(ta, tb);
    if (std::isnan(ta) || std::isnan(tb)) {  // ray parallel to the slab and on its boundary plane
      if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
      continue;
    }
    t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// Camera-to-world pose as rotation columns (right, down, forward = OpenCV camera axes) and centre.
struct CameraPose {
  Vec3 right, down, forward, centre;
  io::Pose matrix() const {
    return {right.x, down.x, forward.x, centre.x, right.y, down.y, forward.y, centre.y,
            right.z, down.z, forward.z, centre.z, 0,       0,      0,         1};
  }
};

// Camera at `eye` looking at `target` with world z up (the ScanNet convention).
inline CameraPose look_at(Vec3 eye, Vec3 target) {
  CameraPose c;
  c.forward = normalize(target - eye);
  c.right = normalize(cross(c.forward, Vec3{0, 0, 1}));
  c.down = cross(c.forward, c.right);
  c.centre = eye;
  return c;
}

}  // namespace esam::synth
