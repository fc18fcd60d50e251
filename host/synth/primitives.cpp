#include "synth/primitives.h"

#include <cmath>

namespace esam::synth {

namespace {

constexpr double kPi = 3.14159265358979323846;

// World ↔ box frame (rotation about z by yaw around the centre).
Vec3 to_local(const Primitive& p, Vec3 x) {
  const Vec3 r = x - p.centre;
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * r.x + s * r.y, -s * r.x + c * r.y, r.z};
}
Vec3 dir_to_world(const Primitive& p, Vec3 v) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x - s * v.y, s * v.x + c * v.y, v.z};
}
Vec3 dir_to_local(const Primitive& p, Vec3 v) {
  const double c = std::cos(p.yaw), s = std::sin(p.yaw);
  return {c * v.x + s * v.y, -s * v.x + c * v.y, v.z};
}

bool intersect_box(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit) {
  const Vec3 lo = to_local(p, o), ld = dir_to_local(p, d);
  double t0 = -1e300, t1 = 1e300;
  int axis0 = -1, axis1 = -1;
  for (int a = 0; a < 3; ++a) {
    if (ld[a] == 0) {
      if (std::abs(lo[a]) > p.half[a]) return false;
      continue;
    }
    double ta = (-p.half[a] - lo[a]) / ld[a], tb = (p.half[a] - lo[a]) / ld[a];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta, axis0 = a;
    if (tb < t1) t1 = tb, axis1 = a;
  }
  if (t0 > t1) return false;
  double t;
  int axis;
  if (t0 > t_min && t0 < t_max)
    t = t0, axis = axis0;
  else if (t1 > t_min && t1 < t_max)
    t = t1, axis = axis1;  // origin inside the box
  else
    return false;
  if (axis < 0) return false;
  Vec3 n{0, 0, 0};
  n[axis] = (lo[axis] + t * ld[axis]) > 0 ? 1 : -1;
  hit.t = t;
  hit.normal = dir_to_world(p, n);
  return true;
}

bool intersect_cylinder(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit) {
  const Vec3 q = o - p.centre;
  const double r = p.half.x, hh = p.half.z;
  bool found = false;
  double best = t_max;
  Vec3 normal;
  // Side: (qx + t dx)² + (qy + t dy)² = r².
  const double a = d.x * d.x + d.y * d.y;
  if (a > 0) {
    const double b = q.x * d.x + q.y * d.y, c = q.x * q.x + q.y * q.y - r * r;
    const double disc = b * b - a * c;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      for (double t : {(-b - sq) / a, (-b + sq) / a}) {
        if (t <= t_min || t >= best) continue;
        const double z = q.z + t * d.z;
        if (std::abs(z) > hh) continue;
        best = t, found = true;
        normal = normalize(Vec3{q.x + t * d.x, q.y + t * d.y, 0});
      }
    }
  }
  // Caps at z = ±hh.
  if (d.z != 0) {
    for (double sgn : {-1.0, 1.0}) {
      const double t = (sgn * hh - q.z) / d.z;
      if (t <= t_min || t >= best) continue;
      const double x = q.x + t * d.x, y = q.y + t * d.y;
      if (x * x + y * y > r * r) continue;
      best = t, found = true;
      normal = {0, 0, sgn};
    }
  }
  if (found) hit.t = best, hit.normal = normal;
  return found;
}

bool intersect_sphere(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit) {
  const Vec3 q = o - p.centre;
  const double a = dot(d, d), b = dot(q, d), c = dot(q, q) - p.half.x * p.half.x;
  const double disc = b * b - a * c;
  if (disc < 0) return false;
  const double sq = std::sqrt(disc);
  for (double t : {(-b - sq) / a, (-b + sq) / a}) {
    if (t <= t_min || t >= t_max) continue;
    hit.t = t;
    hit.normal = normalize(q + d * t);
    return true;
  }
  return false;
}

bool intersect_quad(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit) {
  const int a = p.quad_axis;
  if (d[a] == 0) return false;
  const double t = (p.centre[a] - o[a]) / d[a];
  if (t <= t_min || t >= t_max) return false;
  const Vec3 x = o + d * t;
  for (int b = 0; b < 3; ++b)
    if (b != a && std::abs(x[b] - p.centre[b]) > p.half[b]) return false;
  hit.t = t;
  hit.normal = Vec3{0, 0, 0};
  hit.normal[a] = p.quad_sign;
  return true;
}

// Signed distance (negative inside) for the solids.
double signed_distance(const Primitive& p, Vec3 x) {
  switch (p.shape) {
    case Shape::box: {
      const Vec3 l = to_local(p, x);
      const Vec3 q{std::abs(l.x) - p.half.x, std::abs(l.y) - p.half.y, std::abs(l.z) - p.half.z};
      const double outside = length(vmax(q, Vec3{0, 0, 0}));
      return outside + std::min(std::max(q.x, std::max(q.y, q.z)), 0.0);
    }
    case Shape::cylinder: {
      const Vec3 q = x - p.centre;
      const double dr = std::sqrt(q.x * q.x + q.y * q.y) - p.half.x, dz = std::abs(q.z) - p.half.z;
      const double ox = std::max(dr, 0.0), oz = std::max(dz, 0.0);
      return std::sqrt(ox * ox + oz * oz) + std::min(std::max(dr, dz), 0.0);
    }
    case Shape::sphere:
      return length(x - p.centre) - p.half.x;
    case Shape::quad: {
      double s = 0;
      for (int b = 0; b < 3; ++b) {
        const double e =
            b == p.quad_axis ? std::abs(x[b] - p.centre[b]) : std::max(std::abs(x[b] - p.centre[b]) - p.half[b], 0.0);
        s += e * e;
      }
      return std::sqrt(s);
    }
  }
  return 0;
}

// One rectangular face: centre c, in-plane unit axes u, v with half sizes hu, hv, normal n.
void sample_rect(Vec3 c, Vec3 u, Vec3 v, double hu, double hv, Vec3 n, double spacing, double patch_size, int face,
                 std::vector<SurfaceSample>& out) {
  const int nu = std::max(1, int(std::lround(2 * hu / spacing))), nv = std::max(1, int(std::lround(2 * hv / spacing)));
  const int pu = std::max(1, int(std::lround(2 * hu / patch_size))),
            pv = std::max(1, int(std::lround(2 * hv / patch_size)));
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      const double a = (i + 0.5) / nu, b = (j + 0.5) / nv;
      const int patch = face * 1000000 + std::min(int(a * pu), pu - 1) * 1000 + std::min(int(b * pv), pv - 1);
      out.push_back({c + u * ((2 * a - 1) * hu) + v * ((2 * b - 1) * hv), n, patch});
    }
}

}  // namespace

Primitive make_box(Vec3 centre, Vec3 size, double yaw) {
  Primitive p;
  p.shape = Shape::box, p.centre = centre, p.half = size * 0.5, p.yaw = yaw;
  return p;
}
Primitive make_cylinder(Vec3 base_centre, double radius, double height) {
  Primitive p;
  p.shape = Shape::cylinder, p.centre = base_centre + Vec3{0, 0, height / 2}, p.half = {radius, radius, height / 2};
  return p;
}
Primitive make_sphere(Vec3 centre, double radius) {
  Primitive p;
  p.shape = Shape::sphere, p.centre = centre, p.half = {radius, radius, radius};
  return p;
}
Primitive make_quad(Vec3 centre, Vec3 size, int axis, int sign) {
  Primitive p;
  p.shape = Shape::quad, p.centre = centre, p.half = size * 0.5, p.quad_axis = axis, p.quad_sign = sign;
  p.half[axis] = 0;
  return p;
}

bool intersect(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit) {
  switch (p.shape) {
    case Shape::box:
      return intersect_box(p, o, d, t_min, t_max, hit);
    case Shape::cylinder:
      return intersect_cylinder(p, o, d, t_min, t_max, hit);
    case Shape::sphere:
      return intersect_sphere(p, o, d, t_min, t_max, hit);
    case Shape::quad:
      return intersect_quad(p, o, d, t_min, t_max, hit);
  }
  return false;
}

double surface_distance(const Primitive& p, Vec3 x) { return std::abs(signed_distance(p, x)); }

bool inside(const Primitive& p, Vec3 x, double margin) {
  return p.shape != Shape::quad && signed_distance(p, x) < -margin;
}

Aabb bounds(const Primitive& p) {
  Aabb b;
  if (p.shape == Shape::box) {
    for (int i = 0; i < 8; ++i) {
      const Vec3 l{i & 1 ? p.half.x : -p.half.x, i & 2 ? p.half.y : -p.half.y, i & 4 ? p.half.z : -p.half.z};
      b.add(p.centre + dir_to_world(p, l));
    }
  } else {
    b.add(p.centre - p.half), b.add(p.centre + p.half);
  }
  return b;
}

void sample_surface(const Primitive& p, double spacing, double patch_size, std::vector<SurfaceSample>& out) {
  switch (p.shape) {
    case Shape::box: {
      for (int a = 0; a < 3; ++a)
        for (int s = -1; s <= 1; s += 2) {
          const int ua = (a + 1) % 3, va = (a + 2) % 3;
          Vec3 n{0, 0, 0}, u{0, 0, 0}, v{0, 0, 0};
          n[a] = s, u[ua] = 1, v[va] = 1;
          const size_t first = out.size();
          sample_rect(n * p.half[a], u, v, p.half[ua], p.half[va], n, spacing, patch_size, a * 2 + (s > 0), out);
          for (size_t k = first; k < out.size(); ++k)
            out[k].position = p.centre + dir_to_world(p, out[k].position), out[k].normal = dir_to_world(p, n);
        }
      break;
    }
    case Shape::cylinder: {
      const double r = p.half.x, hh = p.half.z;
      const int nu = std::max(3, int(std::lround(2 * kPi * r / spacing))),
                nz = std::max(1, int(std::lround(2 * hh / spacing)));
      const int pu = std::max(1, int(std::lround(2 * kPi * r / patch_size))),
                pz = std::max(1, int(std::lround(2 * hh / patch_size)));
      for (int j = 0; j < nz; ++j)
        for (int i = 0; i < nu; ++i) {
          const double a = (i + 0.5) / nu, phi = 2 * kPi * a, b = (j + 0.5) / nz;
          const Vec3 n{std::cos(phi), std::sin(phi), 0};
          out.push_back({p.centre + n * r + Vec3{0, 0, (2 * b - 1) * hh}, n,
                         std::min(int(a * pu), pu - 1) * 1000 + std::min(int(b * pz), pz - 1)});
        }
      // Caps: grid cell centres inside the disk (the centre alone for a disk under one cell).
      const int nr = std::max(1, int(std::lround(2 * r / spacing)));
      for (int s = -1; s <= 1; s += 2) {
        const size_t first = out.size();
        for (int j = 0; j < nr; ++j)
          for (int i = 0; i < nr; ++i) {
            const double x = ((i + 0.5) / nr * 2 - 1) * r, y = ((j + 0.5) / nr * 2 - 1) * r;
            if (x * x + y * y <= r * r)
              out.push_back({p.centre + Vec3{x, y, s * hh}, {0, 0, double(s)}, s > 0 ? 2000000 : 1000000});
          }
        if (out.size() == first)
          out.push_back({p.centre + Vec3{0, 0, s * hh}, {0, 0, double(s)}, s > 0 ? 2000000 : 1000000});
      }
      break;
    }
    case Shape::sphere: {
      const double r = p.half.x;
      const int n = std::max(4, int(std::lround(4 * kPi * r * r / (spacing * spacing))));
      const double golden = kPi * (3 - std::sqrt(5.0));
      for (int i = 0; i < n; ++i) {
        const double z = 1 - (i + 0.5) * 2.0 / n, rho = std::sqrt(1 - z * z), phi = golden * i;
        const Vec3 dir{rho * std::cos(phi), rho * std::sin(phi), z};
        // Patches: octants of the sphere.
        out.push_back({p.centre + dir * r, dir, (dir.x > 0) + 2 * (dir.y > 0) + 4 * (dir.z > 0)});
      }
      break;
    }
    case Shape::quad: {
      const int a = p.quad_axis, ua = (a + 1) % 3, va = (a + 2) % 3;
      Vec3 n{0, 0, 0}, u{0, 0, 0}, v{0, 0, 0};
      n[a] = p.quad_sign, u[ua] = 1, v[va] = 1;
      sample_rect(p.centre, u, v, p.half[ua], p.half[va], n, spacing, patch_size, 0, out);
      break;
    }
  }
}

}  // namespace esam::synth
