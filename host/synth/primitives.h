#pragma once
// Analytic primitives of the synthetic scenes: exact ray intersection, distance to the surface, an
// inside test and regular surface sampling (the scene's "mesh vertices").
#include <vector>

#include "synth/geometry.h"

namespace esam::synth {

enum class Shape { box, cylinder, sphere, quad };

struct Primitive {
  Shape shape = Shape::box;
  Vec3 centre;
  // box: half extents in its own frame; cylinder: (radius, radius, half height), vertical axis;
  // sphere: (radius, radius, radius); quad: half extents with 0 along the normal axis.
  Vec3 half;
  double yaw = 0;     // box only: rotation about the world z axis (radians)
  int quad_axis = 2;  // quad only: the normal is quad_sign · e[quad_axis]
  int quad_sign = 1;
};

Primitive make_box(Vec3 centre, Vec3 size, double yaw = 0);
Primitive make_cylinder(Vec3 base_centre, double radius, double height);
Primitive make_sphere(Vec3 centre, double radius);
Primitive make_quad(Vec3 centre, Vec3 size, int axis, int sign);

struct Hit {
  double t = 0;
  Vec3 normal;  // unit, outward (quads: their fixed normal)
};

// Nearest hit with t in (t_min, t_max) of the ray o + t·d (d need not be unit); false when none.
bool intersect(const Primitive& p, Vec3 o, Vec3 d, double t_min, double t_max, Hit& hit);

// Unsigned Euclidean distance from x to the primitive's surface.
double surface_distance(const Primitive& p, Vec3 x);

// x strictly inside the solid by more than `margin` (quads have no inside).
bool inside(const Primitive& p, Vec3 x, double margin);

Aabb bounds(const Primitive& p);

struct SurfaceSample {
  Vec3 position, normal;
  int patch = 0;  // planar patch within the primitive (face and ~patch_size cell): the segment source
};

// Deterministic samples at about `spacing` apart over the whole surface (cell centres of a grid per
// face; a Fibonacci lattice on spheres); at least one sample per face.
void sample_surface(const Primitive& p, double spacing, double patch_size, std::vector<SurfaceSample>& out);

}  // namespace esam::synth
