#pragma once
// A procedural room: the stuff shell (floor, walls, ceiling) and 6–15 thing objects built from
// primitives, with the hard cases online merging must handle (evaluation notes §5.1): two identical
// chairs, objects in contact, a thin poster on a wall, a tiny ball, a long sofa no frame sees whole.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "synth/primitives.h"

namespace esam::synth {

// Class ids of gt/classes.json: 0 void, 1–3 stuff, ≥ 4 things.
enum ClassId : int {
  kWall = 1,
  kFloor,
  kCeiling,
  kChair,
  kTable,
  kShelf,
  kBox,
  kBottle,
  kBook,
  kDesk,
  kMonitor,
  kPicture,
  kBall,
  kSofa,
  kLamp,
  kNumClasses
};
const std::map<int, std::string>& class_names();
inline bool is_stuff(int class_id) { return class_id >= kWall && class_id <= kCeiling; }

struct Material {
  Vec3 albedo, albedo2;  // checker colours (0–1); albedo2 = albedo when plain
  double checker = 0;    // checker cell size in metres (0: none)
  double noise = 0;      // amplitude of the per-5-cm-cell brightness noise
};

struct Part {
  Primitive prim;
  int id = 0;       // part id in gt/frames/part (1-based, unique over the scene, stuff included)
  int object = -1;  // index into Scene::objects; -1 for stuff
  int class_id = 0;
  std::string name;
  Material material;
};

struct Object {
  int instance = 0;  // instance number ≥ 1 (gt/frames/instance); the ScanNet id is 1000·class_id + instance
  int class_id = 0;
  std::string name;
  std::vector<int> parts;  // indices into Scene::parts
  std::string role;        // "", "identical", "contact", "thin", "tiny", "large", "occluder"
  Aabb aabb;
  int encoded_id() const { return 1000 * class_id + instance; }
};

struct Scene {
  Vec3 room;  // the room spans [0, room.x] × [0, room.y] × [0, room.z]
  Vec3 light;
  std::vector<Part> parts;
  std::vector<Object> objects;
  std::vector<Vec3> focus_points;  // what the camera trajectory visits, in order
};

Scene build_scene(uint64_t seed);

// Surface colour (0–1, before shading) of a part at world point x: base colour, checker, cell noise.
Vec3 albedo_at(const Part& part, Vec3 x);

// Lambertian shading from the scene's point light plus ambient, for a surface normal facing the viewer.
Vec3 shade(const Scene& scene, const Part& part, Vec3 x, Vec3 normal);

}  // namespace esam::synth
