// Synthetic scenes, geometry: the PRNG, ray–primitive intersection against sphere tracing of the
// distance function (an independent reference), surface samples, culling against brute force, and the
// mesh vertices.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "synth/ground_truth.h"
#include "synth/raycast.h"
#include "synth/rng.h"

using namespace esam::synth;

namespace {

// Reference first hit by sphere tracing the exact unsigned distance from an origin outside the solid.
bool sphere_trace(const Primitive& p, Vec3 o, Vec3 d, double& t_hit) {
  const Vec3 u = normalize(d);
  double t = 0;
  for (int it = 0; it < 200000 && t < 100; ++it) {
    const double dist = surface_distance(p, o + u * t);
    if (dist < 1e-10) {
      t_hit = t / length(d);
      return true;
    }
    t += dist;
  }
  return false;
}

Primitive random_primitive(Rng& r, int kind) {
  const Vec3 c{r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1)};
  switch (kind) {
    case 0:
      return make_box(c, {r.uniform(0.05, 1), r.uniform(0.05, 1), r.uniform(0.05, 1)}, r.uniform(-3, 3));
    case 1:
      return make_cylinder(c, r.uniform(0.02, 0.6), r.uniform(0.05, 1.2));
    case 2:
      return make_sphere(c, r.uniform(0.02, 0.8));
    default:
      return make_quad(c, {r.uniform(0.1, 2), r.uniform(0.1, 2), r.uniform(0.1, 2)}, r.integer(0, 2),
                       r.chance(0.5) ? 1 : -1);
  }
}

}  // namespace

TEST(SynthRng, Splitmix64KnownValues) {
  // Reference outputs of splitmix64 seeded with 0 (Vigna's splitmix64.c).
  uint64_t s = 0;
  EXPECT_EQ(splitmix64(s), 0xE220A8397B1DCDAFull);
  EXPECT_EQ(splitmix64(s), 0x6E789E6AA1B965F4ull);
  EXPECT_EQ(splitmix64(s), 0x06C45D188009454Full);
  Rng a(42), b(42);
  for (int i = 0; i < 100; ++i) ASSERT_EQ(a.next(), b.next());
  Rng r(7);
  double sum = 0, sq = 0;
  for (int i = 0; i < 20000; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double n = r.normal();
    sum += n, sq += n * n;
  }
  EXPECT_NEAR(sum / 20000, 0, 0.03);
  EXPECT_NEAR(sq / 20000, 1, 0.05);
}

TEST(SynthGeometry, IntersectionMatchesSphereTracing) {
  Rng r(11);
  int hits = 0, total = 0;
  for (int kind = 0; kind < 4; ++kind)
    for (int trial = 0; trial < 300; ++trial) {
      const Primitive p = random_primitive(r, kind);
      // Origin 2.5–4 m from the centre (outside every solid above); aim at a point near the primitive.
      const Vec3 dir0 = normalize(Vec3{r.normal(), r.normal(), r.normal()});
      const Vec3 o = p.centre + dir0 * r.uniform(2.5, 4);
      const Vec3 aim = p.centre + Vec3{r.uniform(-1, 1), r.uniform(-1, 1), r.uniform(-1, 1)} * 0.6;
      const Vec3 d = (aim - o) * r.uniform(0.5, 2);  // not unit: t must scale
      Hit h;
      const bool got = intersect(p, o, d, 1e-9, 1e30, h);
      double t_ref = 0;
      const bool want = sphere_trace(p, o, d, t_ref);
      ++total;
      ASSERT_EQ(got, want) << "kind " << kind << " trial " << trial;
      if (!got) continue;
      ++hits;
      EXPECT_NEAR(h.t, t_ref, 1e-7 * std::max(1.0, t_ref)) << "kind " << kind << " trial " << trial;
      EXPECT_NEAR(length(h.normal), 1, 1e-12);
      EXPECT_LT(surface_distance(p, o + d * h.t), 1e-9);
    }
  EXPECT_GT(hits, total / 4);  // the aim makes most rays hit; both outcomes are exercised
  EXPECT_LT(hits, total);
}

TEST(SynthGeometry, SurfaceSamplesLieOnTheSurface) {
  Rng r(5);
  for (int kind = 0; kind < 4; ++kind) {
    const Primitive p = random_primitive(r, kind);
    std::vector<SurfaceSample> s;
    sample_surface(p, 0.02, 0.25, s);
    ASSERT_FALSE(s.empty());
    for (const auto& x : s) {
      ASSERT_LT(surface_distance(p, x.position), 1e-9) << "kind " << kind;
      ASSERT_NEAR(length(x.normal), 1, 1e-9);
      // The normal points out: a step along it leaves the solid.
      ASSERT_FALSE(inside(p, x.position + x.normal * 1e-4, 0)) << "kind " << kind;
    }
  }
  // Sample count ≈ area / spacing² (a 1 × 0.5 × 0.2 box: area 1.6 m² → 4000 samples at 2 cm).
  std::vector<SurfaceSample> s;
  sample_surface(make_box({0, 0, 0}, {1, 0.5, 0.2}), 0.02, 0.25, s);
  EXPECT_EQ(s.size(), 2u * (50 * 25 + 50 * 10 + 25 * 10));
}

TEST(SynthGeometry, CulledCastMatchesBruteForce) {
  const Scene scene = build_scene(3);
  Rng r(9);
  for (int trial = 0; trial < 3000; ++trial) {
    const Vec3 o{r.uniform(0.5, scene.room.x - 0.5), r.uniform(0.5, scene.room.y - 0.5), r.uniform(1.2, 1.6)};
    const Vec3 d{r.normal(), r.normal(), r.normal()};
    const RayHit got = cast_ray(scene, o, d);
    double best = 1e30;
    int part = -1;
    for (size_t i = 0; i < scene.parts.size(); ++i) {
      Hit h;
      if (intersect(scene.parts[i].prim, o, d, 1e-6, best, h)) best = h.t, part = int(i);
    }
    ASSERT_EQ(got.part, part) << trial;
    ASSERT_EQ(got.t, best) << trial;
    ASSERT_GE(part, 0) << "the room is closed: every ray hits something";
  }
}

TEST(SynthGeometry, MeshVerticesAndSegments) {
  const Scene scene = build_scene(4);
  const MeshVertices m = sample_mesh_vertices(scene, 0.02, 0.25);
  ASSERT_GT(m.size(), 100000u);
  ASSERT_EQ(m.xyzrgb.size(), 6 * m.size());
  std::set<int> segments_seen;
  std::vector<std::set<int>> parts_of_segment;
  for (size_t v = 0; v < m.size(); ++v) {
    const Part& part = scene.parts[m.part[v]];
    const Vec3 x{m.xyzrgb[6 * v], m.xyzrgb[6 * v + 1], m.xyzrgb[6 * v + 2]};
    ASSERT_LT(surface_distance(part.prim, x), 1e-6);  // float32 storage
    ASSERT_EQ(m.semantic[v], part.class_id);
    ASSERT_EQ(m.instance[v], part.object >= 0 ? 1000 * part.class_id + scene.objects[part.object].instance : 0);
    for (int c = 3; c < 6; ++c) ASSERT_TRUE(m.xyzrgb[6 * v + c] >= 0 && m.xyzrgb[6 * v + c] <= 255);
    // Segments are numbered in first-occurrence order and never span two parts.
    ASSERT_LE(m.segment[v], int(parts_of_segment.size()));
    if (m.segment[v] == int(parts_of_segment.size())) parts_of_segment.emplace_back();
    parts_of_segment[m.segment[v]].insert(m.part[v]);
    ASSERT_EQ(parts_of_segment[m.segment[v]].size(), 1u);
  }
  // Hidden contact faces are dropped: no vertex of a thing lies below the floor or inside another solid.
  for (size_t v = 0; v < m.size(); ++v) {
    const Vec3 x{m.xyzrgb[6 * v], m.xyzrgb[6 * v + 1], m.xyzrgb[6 * v + 2]};
    for (size_t q = 0; q < scene.parts.size(); ++q)
      if (int(q) != m.part[v])
        ASSERT_FALSE(inside(scene.parts[q].prim, x, 0.003)) << "vertex " << v << " in part " << q;
  }
}

// The ground-truth mesh keeps only what a frame's depth measured: a vertex in view is observed, one
// behind the visible surface or outside the image is not, and a depth hole hides a vertex.
TEST(SynthGroundTruth, ObservedVerticesAreTheMeasuredSurface) {
  MeshVertices m;
  auto add = [&](double x, double y, double z) {
    m.xyzrgb.insert(m.xyzrgb.end(), {float(x), float(y), float(z), 0.f, 0.f, 0.f});
    m.instance.push_back(0), m.semantic.push_back(1), m.segment.push_back(0), m.part.push_back(0);
  };
  add(0, 0, 2.0);    // on the wall the camera sees at 2 m
  add(0, 0, 2.5);    // behind it
  add(5, 0, 2.0);    // outside the image
  add(0.1, 0, 2.0);  // on the wall, but where the sensor has a hole
  CameraPose cam;
  cam.right = {1, 0, 0}, cam.down = {0, 1, 0}, cam.forward = {0, 0, 1}, cam.centre = {0, 0, 0};
  const esam::io::Intrinsics K{100, 100, 15.5, 11.5};
  const int w = 32, h = 24;
  std::vector<float> clean(size_t(w * h), 2.0f);
  std::vector<uint16_t> mm(size_t(w * h), 2000);
  mm[size_t(std::lround(K.cy)) * w + size_t(std::lround(100 * 0.1 / 2.0 + K.cx))] = 0;
  std::vector<uint8_t> seen;
  mark_observed(m, cam, K, w, h, clean, mm, seen);
  EXPECT_EQ(seen, (std::vector<uint8_t>{1, 0, 0, 0}));
  const MeshVertices kept = select_vertices(m, seen);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_EQ(kept.xyzrgb[2], 2.0f);
}
