// Writing ESAM's processed layout (see processed_writer.h).
#include "io/processed_writer.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include <nlohmann/json.hpp>

#include "esam/error.h"

namespace fs = std::filesystem;

namespace esam::io {

static_assert(std::endian::native == std::endian::little, "the processed files are little-endian");

namespace {

constexpr int64_t kLabelDivisor = 1000;  // ScanNet encoding: 1000·class + instance
constexpr size_t kVertexBytes = 6 * sizeof(float);
constexpr const char* kSyntheticGtFiles =
    "points.bin, instance_mask.bin, semantic_mask.bin, classes.json and segments.json";

bool all_digits(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); });
}

void write_bytes(const fs::path& path, const void* data, size_t bytes) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) fail(path.string(), "cannot create the file");
  f.write(static_cast<const char*>(data), std::streamsize(bytes));
  f.close();
  if (!f) fail(path.string(), "write failed (disk full?)");
}

template <class T>
void write_array(const std::string& path, const std::vector<T>& v) {
  write_bytes(path, v.data(), v.size() * sizeof(T));
}

void copy_file(const std::string& from, const std::string& to) {
  std::error_code ec;
  fs::create_directories(fs::path(to).parent_path(), ec);
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) fail(to, "cannot copy " + from + " here: " + ec.message());
}

std::vector<int64_t> read_int64s(const std::string& path, size_t expected, const std::string& points_path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) fail(path, "cannot open");
  const size_t bytes = size_t(f.tellg());
  if (bytes % sizeof(int64_t) != 0 || bytes / sizeof(int64_t) != expected)
    fail(path, "size " + std::to_string(bytes) + " bytes is not " + std::to_string(expected) +
                   " int64 values, one per vertex of " + points_path);
  std::vector<int64_t> v(expected);
  f.seekg(0);
  f.read(reinterpret_cast<char*>(v.data()), std::streamsize(bytes));
  if (!f) fail(path, "read failed");
  return v;
}

size_t count_vertices(const std::string& path) {
  std::error_code ec;
  const uintmax_t bytes = fs::file_size(path, ec);
  if (ec) fail(path, "cannot read: " + ec.message());
  if (bytes == 0 || bytes % kVertexBytes != 0)
    fail(path, "size " + std::to_string(bytes) +
                   " bytes is not a positive multiple of 24 (float32 x, y, z, r, g, b per vertex)");
  return size_t(bytes / kVertexBytes);
}

std::vector<int64_t> class_list(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array()) fail(where, "is not an array");
  std::vector<int64_t> out;
  for (const auto& v : j) {
    if (!v.is_number_integer() || v.get<int64_t>() <= 0) fail(where, "holds " + v.dump() + ", not a class id >= 1");
    out.push_back(v.get<int64_t>());
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) fail(path, "cannot open");
  try {
    return nlohmann::json::parse(f);
  } catch (const std::exception& e) {
    fail(path, std::string("not valid JSON: ") + e.what());
  }
}

// A stuff class's stand-in: ScanNet200's wall and floor are its stuff classes; anything else is void.
int64_t stuff_stand_in(const std::string& name) {
  if (name == "wall") return 1;
  if (name == "floor") return 3;
  return 0;
}

// One vertex's object id: the instance number of a thing vertex (validated against the encoding), 0
// elsewhere. `owner` records which encoded id each number came from, so two classes sharing a number
// are caught.
int64_t object_id(int64_t encoded, int64_t cls, const std::set<int64_t>& things, std::map<int64_t, int64_t>& owner,
                  const SyntheticGtFiles& files, size_t v) {
  if (encoded == 0) return 0;
  const std::string at = files.instance_mask + ": vertex " + std::to_string(v) + " has id " + std::to_string(encoded);
  if (encoded < 0 || encoded % kLabelDivisor == 0) fail(at, "not 1000·class + instance with instance >= 1");
  const int64_t label = encoded / kLabelDivisor, number = encoded % kLabelDivisor;
  if (!things.count(label)) fail(at, "class " + std::to_string(label) + " is not a thing class of " + files.classes);
  if (label != cls) fail(at, "but " + files.semantic_mask + " gives class " + std::to_string(cls));
  const auto [it, added] = owner.emplace(number, encoded);
  if (!added && it->second != encoded)
    fail(at, "but id " + std::to_string(it->second) + " uses the same object number " + std::to_string(number) +
                 ": the processed layout keys objects by number alone, so each number must belong to one object");
  return number;
}

}  // namespace

ProcessedScenePaths processed_scene_paths(const std::string& root, const std::string& scene) {
  if (scene.empty() || scene == "." || scene == ".." || scene.find('/') != std::string::npos)
    fail("--scene", "'" + scene + "' cannot name a scene (a folder name without '/')");
  if (all_digits(scene))
    fail("--scene", "'" + scene + "' is all digits: ROOT/points/" + scene +
                        ".bin would read as a frame of one processed recording; choose a name with a letter");
  const fs::path r(root);
  ProcessedScenePaths p;
  p.root = root, p.scene = scene;
  p.frame_points = (r / "points" / scene).string();
  p.frame_super_points = (r / "super_points" / scene).string();
  p.frame_instance = (r / "instance_mask" / scene).string();
  p.frame_semantic = (r / "semantic_mask" / scene).string();
  p.points = (r / "points" / (scene + ".bin")).string();
  p.instance_mask = (r / "instance_mask" / (scene + ".bin")).string();
  p.semantic_mask = (r / "semantic_mask" / (scene + ".bin")).string();
  p.scan_dir = (r / "scans" / scene).string();
  p.segments = (r / "scans" / scene / (scene + "_vh_clean_2.0.010000.segs.json")).string();
  return p;
}

std::vector<std::string> existing_scene_entries(const ProcessedScenePaths& p) {
  std::vector<std::string> out;
  for (const std::string* dir : {&p.frame_points, &p.frame_super_points, &p.frame_instance, &p.frame_semantic})
    if (fs::is_directory(*dir) && !fs::is_empty(*dir)) out.push_back(*dir);
  for (const std::string* file : {&p.points, &p.instance_mask, &p.semantic_mask, &p.segments})
    if (fs::exists(*file)) out.push_back(*file);
  return out;
}

void remove_scene_entries(const ProcessedScenePaths& p) {
  std::error_code ec;
  for (const std::string* path : {&p.frame_points, &p.frame_super_points, &p.frame_instance, &p.frame_semantic,
                                  &p.points, &p.instance_mask, &p.semantic_mask, &p.segments}) {
    fs::remove_all(*path, ec);
    if (ec) fail(*path, "cannot remove: " + ec.message());
  }
  // scans/<scene>/ may hold ScanNet's own files: only an emptied folder goes.
  if (fs::is_directory(p.scan_dir) && fs::is_empty(p.scan_dir)) fs::remove(p.scan_dir, ec);
}

FrameFiles processed_frame_files(const ProcessedScenePaths& p, const std::string& name) {
  FrameFiles f;
  f.name = name;
  f.points = (fs::path(p.frame_points) / (name + ".bin")).string();
  f.super_points = (fs::path(p.frame_super_points) / (name + ".bin")).string();
  f.instance_mask = (fs::path(p.frame_instance) / (name + ".bin")).string();
  f.semantic_mask = (fs::path(p.frame_semantic) / (name + ".bin")).string();
  return f;
}

void write_processed_frame(const FrameFiles& files, const ProcessedFrame& frame) {
  const size_t n = frame.points.size();
  require(n > 0 && frame.points.xyz.size() == 3 * n && frame.points.rgb.size() == 3 * n, "write_processed_frame",
          files.points + ": the frame has no points or its xyz / rgb sizes disagree");
  require(frame.superpoints.size() == n, "write_processed_frame",
          files.super_points + ": " + std::to_string(frame.superpoints.size()) + " superpoint ids for " +
              std::to_string(n) + " points");
  std::vector<float> rows(6 * n);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) {
      rows[6 * i + c] = frame.points.xyz[3 * i + c];
      rows[6 * i + 3 + c] = frame.points.rgb[3 * i + c];
    }
  write_array(files.super_points, frame.superpoints);
  for (const auto& [ids, path] :
       {std::pair{&frame.instance, &files.instance_mask}, std::pair{&frame.semantic, &files.semantic_mask}}) {
    if (ids->empty() || path->empty()) continue;
    require(ids->size() == n, "write_processed_frame",
            *path + ": " + std::to_string(ids->size()) + " ids for " + std::to_string(n) + " points");
    write_array(*path, *ids);
  }
  write_array(files.points, rows);
}

std::vector<StandInClass> stand_in_classes(const std::string& path, const std::vector<int64_t>& thing_ids) {
  const nlohmann::json doc = read_json(path);
  if (!doc.is_object()) fail(path, "top level is not an object");
  for (const char* key : {"names", "stuff", "thing"})
    if (!doc.contains(key)) fail(path, std::string("no \"") + key + "\"");
  if (!doc["names"].is_object()) fail(path, "\"names\" is not an object");
  const std::vector<int64_t> stuff = class_list(doc["stuff"], path + " \"stuff\"");
  const std::vector<int64_t> thing = class_list(doc["thing"], path + " \"thing\"");
  if (thing.size() > thing_ids.size())
    fail(path, std::to_string(thing.size()) + " thing classes but only " + std::to_string(thing_ids.size()) +
                   " ScanNet200 thing ids to stand in for them");
  auto name_of = [&](int64_t id) {
    const auto it = doc["names"].find(std::to_string(id));
    return it != doc["names"].end() && it->is_string() ? it->get<std::string>() : std::string();
  };
  std::vector<StandInClass> out;
  for (int64_t id : stuff) {
    if (std::binary_search(thing.begin(), thing.end(), id))
      fail(path, "class " + std::to_string(id) + " is both stuff and thing");
    out.push_back({id, name_of(id), false, stuff_stand_in(name_of(id))});
  }
  for (size_t k = 0; k < thing.size(); ++k) out.push_back({thing[k], name_of(thing[k]), true, thing_ids[k]});
  std::sort(out.begin(), out.end(),
            [](const StandInClass& a, const StandInClass& b) { return a.synthetic_id < b.synthetic_id; });
  return out;
}

SyntheticGtFiles synthetic_gt_files(const std::string& gt_dir) {
  const fs::path d(gt_dir);
  return {(d / "points.bin").string(), (d / "instance_mask.bin").string(), (d / "semantic_mask.bin").string(),
          (d / "classes.json").string(), (d / "segments.json").string()};
}

ProcessedSceneGt convert_synthetic_gt(const std::string& gt_dir, const std::vector<int64_t>& thing_ids) {
  const SyntheticGtFiles files = synthetic_gt_files(gt_dir);
  for (const std::string* f :
       {&files.points, &files.instance_mask, &files.semantic_mask, &files.classes, &files.segments})
    if (!fs::is_regular_file(*f))
      fail(*f, std::string("missing (the ground-truth folder of an esam synth scene holds ") + kSyntheticGtFiles + ")");
  ProcessedSceneGt gt;
  gt.vertices_file = files.points;
  gt.segments_file = files.segments;
  gt.num_vertices = count_vertices(files.points);
  gt.classes = stand_in_classes(files.classes, thing_ids);
  const std::vector<int64_t> encoded = read_int64s(files.instance_mask, gt.num_vertices, files.points);
  const std::vector<int64_t> cls = read_int64s(files.semantic_mask, gt.num_vertices, files.points);

  std::map<int64_t, int64_t> stand_in;  // synthetic id → ScanNet200 id (absent: void)
  std::set<int64_t> things;
  for (const StandInClass& c : gt.classes) {
    stand_in[c.synthetic_id] = c.scannet_id;
    if (c.thing) things.insert(c.synthetic_id);
  }
  std::map<int64_t, int64_t> owner;  // object number → the encoded id it belongs to
  gt.instance.resize(gt.num_vertices);
  gt.semantic.resize(gt.num_vertices);
  for (size_t v = 0; v < gt.num_vertices; ++v) {
    if (cls[v] < 0)
      fail(files.semantic_mask, "vertex " + std::to_string(v) + " has negative class " + std::to_string(cls[v]));
    const auto it = stand_in.find(cls[v]);
    gt.semantic[v] = it == stand_in.end() ? 0 : it->second;
    gt.instance[v] = object_id(encoded[v], cls[v], things, owner, files, v);
  }
  gt.num_objects = owner.size();
  return gt;
}

void write_processed_scene_gt(const ProcessedScenePaths& p, const ProcessedSceneGt& gt) {
  require(gt.instance.size() == gt.num_vertices && gt.semantic.size() == gt.num_vertices, "write_processed_scene_gt",
          p.instance_mask + ": the ids do not match the " + std::to_string(gt.num_vertices) + " vertices");
  copy_file(gt.vertices_file, p.points);
  write_array(p.instance_mask, gt.instance);
  write_array(p.semantic_mask, gt.semantic);
  copy_file(gt.segments_file, p.segments);
}

}  // namespace esam::io
