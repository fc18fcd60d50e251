#include "synth/scene.h"

#include <cmath>

#include "synth/rng.h"

namespace esam::synth {

const std::map<int, std::string>& class_names() {
  static const std::map<int, std::string> names = {
      {kWall, "wall"},       {kFloor, "floor"},     {kCeiling, "ceiling"}, {kChair, "chair"}, {kTable, "table"},
      {kShelf, "shelf"},     {kBox, "box"},         {kBottle, "bottle"},   {kBook, "book"},   {kDesk, "desk"},
      {kMonitor, "monitor"}, {kPicture, "picture"}, {kBall, "ball"},       {kSofa, "sofa"},   {kLamp, "lamp"}};
  return names;
}

namespace {

constexpr double kPi = 3.14159265358979323846;

// A small shared palette so that colours repeat across instances (nothing can segment by colour).
const Vec3 kPalette[] = {{0.55, 0.38, 0.22}, {0.72, 0.70, 0.66}, {0.20, 0.30, 0.55}, {0.60, 0.15, 0.12},
                         {0.25, 0.45, 0.25}, {0.15, 0.15, 0.17}, {0.85, 0.80, 0.55}};

Material plain(Vec3 c, double noise = 0.06) { return {c, c, 0, noise}; }
Material checker(Vec3 a, Vec3 b, double cell) { return {a, b, cell, 0.04}; }

class Builder {
 public:
  Builder(Scene& s, Rng& rng) : s_(s), rng_(rng) {}

  Material palette(double noise = 0.06) { return plain(kPalette[rng_.integer(0, 6)], noise); }

  int begin(int class_id, const std::string& name, const std::string& role = "") {
    Object o;
    o.instance = int(s_.objects.size()) + 1;
    o.class_id = class_id, o.name = name, o.role = role;
    s_.objects.push_back(o);
    return int(s_.objects.size()) - 1;
  }
  void part(int object, const std::string& name, const Primitive& prim, const Material& m) {
    Part p;
    p.prim = prim, p.object = object, p.name = name, p.material = m;
    p.class_id = object >= 0 ? s_.objects[object].class_id : 0;
    add(p, object);
  }
  void stuff(int class_id, const std::string& name, const Primitive& prim, const Material& m) {
    Part p;
    p.prim = prim, p.class_id = class_id, p.name = name, p.material = m;
    add(p, -1);
  }

 private:
  void add(Part p, int object) {
    p.id = int(s_.parts.size()) + 1;
    s_.parts.push_back(p);
    if (object >= 0) {
      s_.objects[object].parts.push_back(int(s_.parts.size()) - 1);
      s_.objects[object].aabb.add(bounds(p.prim));
    }
  }
  Scene& s_;
  Rng& rng_;
};

// Rotate an offset (dx, dy) by yaw: places composite parts in the object's frame.
Vec3 place(Vec3 origin, double yaw, double dx, double dy, double z) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return {origin.x + c * dx - s * dy, origin.y + s * dx + c * dy, z};
}

// Chair facing +x of its frame: seat, back, four legs. Geometry and material are arguments so that
// two chairs can be identical.
void chair(Builder& b, Vec3 at, double yaw, const Material& m, const std::string& role) {
  const int o = b.begin(kChair, "chair", role);
  const double seat = 0.46, h = 0.45, leg = 0.035;
  b.part(o, "seat", make_box({at.x, at.y, h - 0.025}, {seat, seat, 0.05}, yaw), m);
  b.part(o, "back", make_box(place(at, yaw, -seat / 2 + 0.025, 0, h + 0.2), {0.05, seat, 0.5}, yaw),
         m);  // overlaps the seat edge
  for (int i = 0; i < 4; ++i) {
    const double dx = (i & 1 ? 1 : -1) * (seat / 2 - 0.04), dy = (i & 2 ? 1 : -1) * (seat / 2 - 0.04);
    b.part(o, "leg", make_box(place(at, yaw, dx, dy, (h - 0.05) / 2), {leg, leg, h - 0.05}, yaw), m);
  }
}

}  // namespace

Scene build_scene(uint64_t seed) {
  Scene s;
  Rng rng(hash_combine(seed, 0x5CE7E));
  Builder b(s, rng);
  const double L = rng.uniform(5.6, 6.8), W = rng.uniform(4.6, 5.4), H = rng.uniform(2.6, 2.9);
  s.room = {L, W, H};
  s.light = {L * rng.uniform(0.4, 0.6), W * rng.uniform(0.4, 0.6), H - 0.3};

  // Room shell: quads facing inwards. Walls share one class (and one colour family).
  const Material wall = plain({0.80, 0.78, 0.72}, 0.05);
  b.stuff(kFloor, "floor", make_quad({L / 2, W / 2, 0}, {L, W, 0}, 2, 1),
          checker({0.50, 0.42, 0.33}, {0.42, 0.35, 0.27}, 0.3));
  b.stuff(kCeiling, "ceiling", make_quad({L / 2, W / 2, H}, {L, W, 0}, 2, -1), plain({0.92, 0.92, 0.90}, 0.02));
  b.stuff(kWall, "wall", make_quad({0, W / 2, H / 2}, {0, W, H}, 0, 1), wall);
  b.stuff(kWall, "wall", make_quad({L, W / 2, H / 2}, {0, W, H}, 0, -1), wall);
  b.stuff(kWall, "wall", make_quad({L / 2, 0, H / 2}, {L, 0, H}, 1, 1), wall);
  b.stuff(kWall, "wall", make_quad({L / 2, W, H / 2}, {L, 0, H}, 1, -1), wall);

  // Large: a sofa along the back wall (y = W), longer than any single view can hold at these distances.
  {
    const int o = b.begin(kSofa, "sofa", "large");
    const Material m = checker(kPalette[rng.integer(2, 4)], kPalette[5], 0.12);
    const double len = L - 1.0, d = 0.9, x0 = 0.5 + len / 2, y0 = W - d / 2 - 0.02;
    b.part(o, "base", make_box({x0, y0, 0.22}, {len - 0.3, d, 0.44}), m);
    b.part(o, "backrest", make_box({x0, W - 0.12, 0.62}, {len - 0.3, 0.2, 0.36}), m);
    b.part(o, "arm", make_box({x0 - len / 2 + 0.075, y0, 0.3}, {0.15, d, 0.6}), m);
    b.part(o, "arm", make_box({x0 + len / 2 - 0.075, y0, 0.3}, {0.15, d, 0.6}), m);
    s.focus_points.push_back({x0 - len / 2 + 0.6, y0, 0.5});
    s.focus_points.push_back({x0 + len / 2 - 0.6, y0, 0.5});
  }

  // Shelf against the left wall (x = 0) with items standing on its boards (contact).
  {
    const int o = b.begin(kShelf, "shelf");
    const Material m = plain(kPalette[0]);
    const double w = 0.9, dep = 0.35, h = 1.8, yc = rng.uniform(1.0, 1.6), xc = dep / 2 + 0.01;
    b.part(o, "side", make_box({xc, yc - w / 2 + 0.01, h / 2}, {dep, 0.02, h}), m);
    b.part(o, "side", make_box({xc, yc + w / 2 - 0.01, h / 2}, {dep, 0.02, h}), m);
    b.part(o, "back", make_box({0.015, yc, h / 2}, {0.01, w - 0.04, h}), m);
    const double boards[] = {0.05, 0.65, 1.25, 1.79};
    for (double z : boards) b.part(o, "board", make_box({xc, yc, z - 0.01}, {dep, w - 0.04, 0.02}), m);
    const int box = b.begin(kBox, "box", "contact");
    b.part(box, "box", make_box({xc, yc - 0.15, 0.65 + 0.11}, {0.25, 0.3, 0.22}, rng.uniform(-0.1, 0.1)), b.palette());
    if (rng.chance(0.8)) {
      const int bottle = b.begin(kBottle, "bottle");
      const Material bm = b.palette(0.02);
      b.part(bottle, "body", make_cylinder({xc, yc + 0.25, 0.65}, 0.04, 0.22), bm);
      b.part(bottle, "neck", make_cylinder({xc, yc + 0.25, 0.87}, 0.015, 0.07), bm);
    }
    // Stacked books: each in contact with the one below.
    const int books = rng.integer(1, 2);
    for (int k = 0; k < books; ++k) {
      const int bk = b.begin(kBook, "book", "contact");
      b.part(bk, "book", make_box({xc, yc + 0.05, 1.25 + 0.02 + k * 0.04}, {0.24, 0.17, 0.04}, 0.05 * k), b.palette());
    }
    s.focus_points.push_back({xc, yc, 1.0});
  }

  // Table with a box on top (contact) and two identical chairs; a floor lamp between the table and the
  // sofa side of the path (occluder); a tiny ball on the floor.
  const Vec3 table_at{L * rng.uniform(0.35, 0.45), W * rng.uniform(0.42, 0.5), 0};
  {
    const int o = b.begin(kTable, "table");
    const Material m = plain(kPalette[0]);
    const double tw = 1.2, td = 0.8, th = 0.75;
    b.part(o, "top", make_box({table_at.x, table_at.y, th - 0.02}, {tw, td, 0.04}), m);
    for (int i = 0; i < 4; ++i)
      b.part(o, "leg",
             make_box({table_at.x + (i & 1 ? 1 : -1) * (tw / 2 - 0.06), table_at.y + (i & 2 ? 1 : -1) * (td / 2 - 0.06),
                       (th - 0.04) / 2},
                      {0.05, 0.05, th - 0.04}),
             m);
    const int box = b.begin(kBox, "box", "contact");
    b.part(box, "box",
           make_box({table_at.x + 0.25, table_at.y - 0.1, th + 0.09}, {0.3, 0.22, 0.18}, rng.uniform(-0.4, 0.4)),
           b.palette());
    const Material cm = b.palette();
    chair(b, {table_at.x - 0.85, table_at.y + rng.uniform(-0.15, 0.15), 0}, 0.0, cm, "identical");
    chair(b, {table_at.x + 0.85, table_at.y + rng.uniform(-0.15, 0.15), 0}, kPi, cm, "identical");
    s.focus_points.push_back({table_at.x, table_at.y, 0.6});

    const int ball = b.begin(kBall, "ball", "tiny");
    b.part(ball, "ball", make_sphere({table_at.x + rng.uniform(-0.3, 0.3), table_at.y - 0.75, 0.04}, 0.04),
           b.palette(0.0));

    const int lamp = b.begin(kLamp, "lamp", "occluder");
    const Material lm = plain(kPalette[5], 0.02);
    const Vec3 la{table_at.x + 0.3, table_at.y + 1.1, 0};
    b.part(lamp, "base", make_cylinder(la, 0.15, 0.03), lm);
    b.part(lamp, "pole", make_cylinder(la + Vec3{0, 0, 0.03}, 0.02, 1.35), lm);
    b.part(lamp, "shade", make_cylinder(la + Vec3{0, 0, 1.38}, 0.2, 0.25), plain(kPalette[6], 0.03));
  }

  // Desk against the front wall (y = 0) with a monitor standing on it.
  {
    const int o = b.begin(kDesk, "desk");
    const Material m = plain(kPalette[1]);
    const double dw = 1.4, dd = 0.7, dh = 0.74, xc = L * rng.uniform(0.62, 0.72), yc = dd / 2 + 0.02;
    b.part(o, "top", make_box({xc, yc, dh - 0.015}, {dw, dd, 0.03}), m);
    b.part(o, "panel", make_box({xc - dw / 2 + 0.02, yc, (dh - 0.03) / 2}, {0.04, dd - 0.04, dh - 0.03}), m);
    b.part(o, "panel", make_box({xc + dw / 2 - 0.02, yc, (dh - 0.03) / 2}, {0.04, dd - 0.04, dh - 0.03}), m);
    const int mon = b.begin(kMonitor, "monitor", "contact");
    const Material mm = plain(kPalette[5], 0.02);
    b.part(mon, "base", make_box({xc, yc, dh + 0.01}, {0.25, 0.18, 0.02}), mm);
    b.part(mon, "stand", make_cylinder({xc, yc, dh + 0.02}, 0.025, 0.18), mm);
    b.part(mon, "screen", make_box({xc, yc - 0.02, dh + 0.2 + 0.17}, {0.6, 0.04, 0.36}), mm);
    s.focus_points.push_back({xc, yc, 0.9});
  }

  // Thin: a 1 cm poster flat on the right wall (x = L).
  {
    const int o = b.begin(kPicture, "poster", "thin");
    b.part(o, "poster", make_box({L - 0.005, W * rng.uniform(0.3, 0.6), 1.5}, {0.01, 0.6, 0.85}),
           checker(kPalette[rng.integer(2, 4)], kPalette[6], 0.15));
    s.focus_points.push_back({L - 0.1, s.objects[o].aabb.lo.y + 0.3, 1.3});
  }

  // An extra plain box on the floor (when under 15 objects) keeps the count varying between seeds.
  if (s.objects.size() < 15 && rng.chance(0.5)) {
    const int o = b.begin(kBox, "box");
    b.part(o, "box", make_box({L * 0.82, W * 0.45, 0.2}, {0.4, 0.4, 0.4}, rng.uniform(0, kPi)), b.palette());
  }
  return s;
}

Vec3 albedo_at(const Part& part, Vec3 x) {
  const Material& m = part.material;
  Vec3 c = m.albedo;
  if (m.checker > 0) {
    const long k =
        long(std::floor(x.x / m.checker)) + long(std::floor(x.y / m.checker)) + long(std::floor(x.z / m.checker));
    if (k & 1) c = m.albedo2;
  }
  if (m.noise > 0) {
    const auto cell = [](double v) { return uint64_t(int64_t(std::floor(v / 0.05))); };
    const uint64_t h = hash_combine(hash_combine(hash_combine(uint64_t(part.id), cell(x.x)), cell(x.y)), cell(x.z));
    c = c * (1 + m.noise * (double(h >> 11) * 0x1.0p-53 * 2 - 1));
  }
  return c;
}

Vec3 shade(const Scene& scene, const Part& part, Vec3 x, Vec3 normal) {
  const double lambert = std::max(0.0, dot(normal, normalize(scene.light - x)));
  return albedo_at(part, x) * (0.35 + 0.65 * lambert);
}

}  // namespace esam::synth
