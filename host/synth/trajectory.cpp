#include "synth/trajectory.h"

#include <algorithm>
#include <cmath>

#include "synth/rng.h"

namespace esam::synth {

namespace {

struct Waypoint {
  Vec3 eye, target;
};

Vec3 catmull_rom(Vec3 p0, Vec3 p1, Vec3 p2, Vec3 p3, double t) {
  const double t2 = t * t, t3 = t2 * t;
  return 0.5 * ((2 * p1) + (p2 - p0) * t + (2 * p0 - 5 * p1 + 4 * p2 - p3) * t2 + (3 * p1 - p0 - 3 * p2 + p3) * t3);
}

const Object& find(const Scene& s, const std::string& name) {
  for (const auto& o : s.objects)
    if (o.name == name) return o;
  return s.objects.front();  // build_scene always creates the named objects
}

Vec3 centre_of(const Aabb& b) { return (b.lo + b.hi) * 0.5; }

// Keeps the eye inside the room and away from tall objects (top above 1 m: the lamp, the shelf) by a
// radial push out of a circle around them. Both steps are continuous in the eye position, so a
// smooth path stays continuous.
Vec3 keep_clear(const Scene& s, Vec3 eye) {
  eye.x = std::clamp(eye.x, 0.7, s.room.x - 0.7);
  eye.y = std::clamp(eye.y, 0.7, s.room.y - 0.7);
  for (const auto& o : s.objects) {
    if (o.aabb.hi.z < 1.0) continue;
    const Vec3 c = (o.aabb.lo + o.aabb.hi) * 0.5;
    const double radius = 0.5 * std::hypot(o.aabb.hi.x - o.aabb.lo.x, o.aabb.hi.y - o.aabb.lo.y) + 0.3;
    const double dx = eye.x - c.x, dy = eye.y - c.y, r = std::hypot(dx, dy);
    if (r >= radius || r == 0) continue;
    eye.x = c.x + dx * radius / r, eye.y = c.y + dy * radius / r;
  }
  return eye;
}

std::vector<Waypoint> waypoints(const Scene& s) {
  const Vec3 table = centre_of(find(s, "table").aabb), shelf = centre_of(find(s, "shelf").aabb);
  const Aabb sofa = find(s, "sofa").aabb;
  const Vec3 desk = centre_of(find(s, "desk").aabb), poster = centre_of(find(s, "poster").aabb);
  const double W = s.room.y;
  const Vec3 sofa_left{sofa.lo.x + 0.8, sofa.hi.y - 0.45, 0.5}, sofa_right{sofa.hi.x - 0.8, sofa.hi.y - 0.45, 0.5};
  return {
      {{table.x - 0.3, table.y + 1.9, 0}, {table.x, table.y, 0.6}},  // past the lamp: occlusion
      {{1.9, shelf.y + 0.3, 0}, {shelf.x, shelf.y, 1.0}},
      {{sofa_left.x + 0.3, W - 2.0, 0}, sofa_left},  // sweep along the sofa at ~1.6 m: never whole
      {{sofa_right.x - 0.3, W - 2.0, 0}, sofa_right},
      {{s.room.x - 2.0, poster.y, 0}, {poster.x, poster.y, 1.3}},
      {{desk.x, 2.0, 0}, {desk.x, desk.y, 0.9}},
      {{table.x + 0.4, table.y - 1.8, 0}, {table.x, table.y, 0.6}},  // the revisit
  };
}

// Position along the path (0..1) of the frame at `t` (0..1 over the sequence) when the path is walked
// `laps` times, back and forth.
double along_laps(double t, int laps) {
  if (laps <= 1) return t;
  const double u = t * laps;
  const int lap = std::min(int(u), laps - 1);
  const double frac = u - lap;
  return lap % 2 == 0 ? frac : 1 - frac;
}

}  // namespace

std::vector<CameraPose> make_trajectory(const Scene& scene, int frames, bool fast, uint64_t seed, int laps) {
  const auto wp = waypoints(scene);
  const int segs = int(wp.size()) - 1, dense = 128;
  // Dense samples of the spline (eye kept clear of obstacles, and target) with a cumulative length
  // that counts eye travel plus view rotation (1 rad ≙ 1 m), so that frames are spaced evenly in both.
  std::vector<Waypoint> path;
  std::vector<double> arc{0};
  for (int s = 0; s < segs; ++s)
    for (int k = 0; k < dense + (s == segs - 1); ++k) {
      const auto at = [&](int i) { return wp[std::clamp(i, 0, int(wp.size()) - 1)]; };
      const double t = double(k) / dense;
      const Vec3 eye = catmull_rom(at(s - 1).eye, at(s).eye, at(s + 1).eye, at(s + 2).eye, t);
      path.push_back(
          {keep_clear(scene, eye), catmull_rom(at(s - 1).target, at(s).target, at(s + 1).target, at(s + 2).target, t)});
      if (path.size() < 2) continue;
      const Waypoint &a = path[path.size() - 2], &b = path.back();
      const double turn =
          std::acos(std::clamp(dot(normalize(a.target - a.eye), normalize(b.target - b.eye)), -1.0, 1.0));
      arc.push_back(arc.back() + length(b.eye - a.eye) + turn);
    }
  Rng rng(hash_combine(seed, 0x7A7EC7));
  std::vector<CameraPose> poses;
  for (int f = 0; f < frames; ++f) {
    double s = along_laps(frames == 1 ? 0 : double(f) / (frames - 1), laps);
    if (fast && f > 0 && f < frames - 1) s = std::clamp(s + rng.uniform(-0.4, 0.4) / (frames - 1), 0.0, 1.0);
    const double want = s * arc.back();
    size_t i = 0;
    while (i + 2 < arc.size() && arc[i + 1] < want) ++i;
    const double span = arc[i + 1] - arc[i], a = span > 0 ? std::clamp((want - arc[i]) / span, 0.0, 1.0) : 0;
    Vec3 eye = lerp(path[i].eye, path[i + 1].eye, a), target = lerp(path[i].target, path[i + 1].target, a);
    eye.z = 1.4 + 0.2 * std::sin(2 * 3.14159265358979323846 * 1.5 * s);  // 1.2–1.6 m
    const double jitter = fast ? 0.15 : 0.05;
    target = target + Vec3{rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter), rng.uniform(-jitter, jitter)};
    poses.push_back(look_at(eye, target));
  }
  return poses;
}

std::vector<io::Pose> add_pose_noise(const std::vector<io::Pose>& poses, double metres, uint64_t seed) {
  if (metres <= 0) return poses;
  Rng rng(hash_combine(seed, 0xD21F7));
  const double step = metres / std::sqrt(double(std::max<size_t>(poses.size(), 1)));
  const double rot_step = step / 0.02 * (3.14159265358979323846 / 180);  // 1° per 2 cm
  Vec3 dt{0, 0, 0}, dr{0, 0, 0};
  std::vector<io::Pose> out;
  for (const auto& p : poses) {
    dt = dt + Vec3{rng.normal(), rng.normal(), rng.normal()} * step;
    dr = dr + Vec3{rng.normal(), rng.normal(), rng.normal()} * rot_step;
    // Rotation by the small axis-angle vector dr (Rodrigues), applied in the world frame about the camera centre.
    const double th = length(dr);
    const Vec3 k = th > 0 ? dr * (1 / th) : Vec3{1, 0, 0};
    const double c = std::cos(th), s = std::sin(th), C = 1 - c;
    const double R[9] = {c + k.x * k.x * C,       k.x * k.y * C - k.z * s, k.x * k.z * C + k.y * s,
                         k.y * k.x * C + k.z * s, c + k.y * k.y * C,       k.y * k.z * C - k.x * s,
                         k.z * k.x * C - k.y * s, k.z * k.y * C + k.x * s, c + k.z * k.z * C};
    io::Pose q = p;
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 3; ++col)
        q[r * 4 + col] = R[r * 3] * p[col] + R[r * 3 + 1] * p[4 + col] + R[r * 3 + 2] * p[8 + col];
    q[3] += dt.x, q[7] += dt.y, q[11] += dt.z;
    out.push_back(q);
  }
  return out;
}

}  // namespace esam::synth
