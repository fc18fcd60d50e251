// Ground-truth readers (see gt_loader.h).
#include "eval/gt_loader.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "esam/error.h"
#include "eval/binary_file.h"
#include "eval/instance_ap.h"
#include "eval/scannet_labels.h"

namespace esam::eval {
namespace {

namespace fs = std::filesystem;
constexpr const char* kWhere = "eval::load_ground_truth";
// The largest class id whose 1000·class + 999 still fits the evaluator's uint32 ids.
constexpr int64_t kMaxClass = (int64_t(std::numeric_limits<uint32_t>::max()) - (kLabelDivisor - 1)) / kLabelDivisor;

std::vector<float> read_vertices(const std::string& path) {
  const std::vector<float> rows = read_binary_rows<float>(path, 6);
  const size_t nv = rows.size() / 6;
  require(nv > 0, kWhere, path + ": no vertices");
  require(nv <= std::numeric_limits<uint32_t>::max(), kWhere, path + ": too many vertices");
  std::vector<float> xyz(3 * nv);
  for (size_t v = 0; v < nv; ++v)
    for (size_t d = 0; d < 3; ++d) {
      xyz[3 * v + d] = rows[6 * v + d];
      require(std::isfinite(xyz[3 * v + d]), kWhere,
              path + ": vertex " + std::to_string(v) + " has a non-finite coordinate");
    }
  return xyz;
}

std::vector<int64_t> read_per_vertex(const std::string& path, size_t nv, const std::string& points_path) {
  std::vector<int64_t> v = read_binary_rows<int64_t>(path, 1);
  require(v.size() == nv, kWhere,
          path + ": " + std::to_string(v.size()) + " values but " + points_path + " has " + std::to_string(nv) +
              " vertices");
  return v;
}

std::vector<int64_t> int_list(const nlohmann::json& j, const std::string& what) {
  require(j.is_array(), kWhere, what + " is not an array");
  std::vector<int64_t> out;
  for (size_t i = 0; i < j.size(); ++i)
    out.push_back(json_integer(j[i], 0, kMaxClass, what + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace

std::vector<uint32_t> read_segments(const std::string& path, size_t num_vertices) {
  const nlohmann::json doc = read_json_file(path);
  require(doc.is_object() && doc.contains("segIndices"), kWhere, path + ": no \"segIndices\"");
  const nlohmann::json& s = doc["segIndices"];
  require(s.is_array(), kWhere, path + ": \"segIndices\" is not an array");
  require(s.size() == num_vertices, kWhere,
          path + ": " + std::to_string(s.size()) + " segment ids for " + std::to_string(num_vertices) + " vertices");
  std::vector<uint32_t> out(s.size());
  for (size_t v = 0; v < s.size(); ++v) {
    // Fast path for the common case; json_integer gives the message otherwise.
    if (s[v].is_number_unsigned() && s[v].get<uint64_t>() <= std::numeric_limits<uint32_t>::max()) {
      out[v] = uint32_t(s[v].get<uint64_t>());
      continue;
    }
    out[v] = uint32_t(
        json_integer(s[v], 0, std::numeric_limits<uint32_t>::max(), path + " segIndices[" + std::to_string(v) + "]"));
  }
  return out;
}

GroundTruth load_synthetic_gt(const std::string& gt_dir, const std::optional<std::vector<int64_t>>& stuff_ids) {
  const fs::path d(gt_dir);
  const std::string points_path = (d / "points.bin").string(), inst_path = (d / "instance_mask.bin").string(),
                    sem_path = (d / "semantic_mask.bin").string(), classes_path = (d / "classes.json").string(),
                    seg_path = (d / "segments.json").string();
  GroundTruth gt;
  gt.source = "synthetic scene " + gt_dir;
  gt.layout = "synthetic";
  gt.gt_order = GtOrder::encoded_id;
  gt.vertices_xyz = read_vertices(points_path);
  const size_t nv = gt.vertices_xyz.size() / 3;
  const std::vector<int64_t> inst = read_per_vertex(inst_path, nv, points_path);
  const std::vector<int64_t> sem = read_per_vertex(sem_path, nv, points_path);

  const nlohmann::json classes = read_json_file(classes_path);
  require(classes.is_object(), kWhere, classes_path + ": top level is not an object");
  for (const char* k : {"names", "stuff", "thing"})
    require(classes.contains(k), kWhere, classes_path + ": no \"" + k + "\"");
  require(classes["names"].is_object(), kWhere, classes_path + ": \"names\" is not an object");
  for (auto& [k, v] : classes["names"].items()) {
    require(v.is_string(), kWhere, classes_path + ": name of class \"" + k + "\" is not a string");
    int64_t id = -1;
    try {
      size_t used = 0;
      id = std::stoll(k, &used);
      if (used != k.size()) id = -1;
    } catch (const std::exception&) {
    }
    require(id >= 0 && id <= kMaxClass, kWhere, classes_path + ": \"names\" key \"" + k + "\" is not a class id");
    gt.class_names[int32_t(id)] = v.get<std::string>();
  }
  const std::vector<int64_t> stuff = int_list(classes["stuff"], classes_path + " \"stuff\"");
  const std::vector<int64_t> thing = int_list(classes["thing"], classes_path + " \"thing\"");
  require(!thing.empty(), kWhere, classes_path + ": \"thing\" is empty");
  const std::set<int64_t> stuff_set(stuff.begin(), stuff.end()), thing_set(thing.begin(), thing.end());
  for (int64_t t : thing) {
    require(t > 0, kWhere, classes_path + ": thing class 0 (0 is void)");
    require(!stuff_set.count(t), kWhere, classes_path + ": class " + std::to_string(t) + " is both stuff and thing");
  }
  const std::set<int64_t> void_set =
      stuff_ids ? std::set<int64_t>(stuff_ids->begin(), stuff_ids->end()) : std::set<int64_t>{};
  for (int64_t t : thing_set)
    if (!void_set.count(t)) gt.thing_labels.push_back(int32_t(t));
  require(!gt.thing_labels.empty(), kWhere, "--stuff-ids leaves no thing class of " + classes_path);

  gt.gt_ids.resize(nv);
  for (size_t v = 0; v < nv; ++v) {
    const int64_t id = inst[v], s = sem[v];
    require(s >= 0, kWhere, sem_path + ": vertex " + std::to_string(v) + " has negative class " + std::to_string(s));
    if (id == 0) continue;
    const std::string at = inst_path + ": vertex " + std::to_string(v) + " has id " + std::to_string(id);
    require(id > 0 && id / kLabelDivisor <= kMaxClass, kWhere, at + " (not 1000·class + instance)");
    require(id % kLabelDivisor >= 1, kWhere, at + ": instance number 0 (must be >= 1)");
    const int64_t label = id / kLabelDivisor;
    require(thing_set.count(label), kWhere,
            at + ": class " + std::to_string(label) + " is not a thing class of " + classes_path);
    require(label == s, kWhere, at + " but " + sem_path + " gives class " + std::to_string(s));
    if (!void_set.count(label)) gt.gt_ids[v] = uint32_t(id);
  }

  if (fs::exists(seg_path)) {
    gt.segments = read_segments(seg_path, nv);
    gt.segments_file = seg_path;
  }
  return gt;
}

GroundTruth load_scannet_gt(const std::string& root, const std::string& scene, const std::string& label_set,
                            const std::optional<std::vector<int64_t>>& stuff_ids) {
  require(!scene.empty() && scene.find('/') == std::string::npos, kWhere, "bad scene name \"" + scene + "\"");
  const ScanNetLabels labels = scannet_labels(label_set);
  const fs::path r(root);
  const std::string points_path = (r / "points" / (scene + ".bin")).string(),
                    inst_path = (r / "instance_mask" / (scene + ".bin")).string(),
                    sem_path = (r / "semantic_mask" / (scene + ".bin")).string(),
                    seg_path = (r / "scans" / scene / (scene + "_vh_clean_2.0.010000.segs.json")).string();
  GroundTruth gt;
  gt.source = "ScanNet layout " + root + ", scene " + scene + " (" + label_set + " labels)";
  gt.layout = "processed";
  gt.gt_order = GtOrder::object_id;
  gt.vertices_xyz = read_vertices(points_path);
  const size_t nv = gt.vertices_xyz.size() / 3;
  const std::vector<int64_t> inst = read_per_vertex(inst_path, nv, points_path);
  const std::vector<int64_t> sem = read_per_vertex(sem_path, nv, points_path);

  const std::vector<int64_t>& stuff = stuff_ids ? *stuff_ids : labels.stuff_ids;
  const std::set<int64_t> stuff_set(stuff.begin(), stuff.end());
  std::set<int64_t> thing_set;
  for (int64_t id : labels.valid_ids)
    if (!stuff_set.count(id)) {
      thing_set.insert(id);
      gt.thing_labels.push_back(int32_t(id));
    }
  require(!gt.thing_labels.empty(), kWhere, "--stuff-ids leaves no thing class of " + label_set);

  gt.gt_ids.resize(nv);
  // The class of each object id's thing vertices, and the first vertex that gave it.
  std::vector<std::pair<int64_t, size_t>> object_class(kLabelDivisor, {-1, 0});
  for (size_t v = 0; v < nv; ++v) {
    const int64_t id = inst[v], s = sem[v];
    require(s >= 0, kWhere, sem_path + ": vertex " + std::to_string(v) + " has negative class " + std::to_string(s));
    require(id >= 0 && id < int64_t(kLabelDivisor), kWhere,
            inst_path + ": vertex " + std::to_string(v) + " has object id " + std::to_string(id) +
                " (must be 0..999 to be encoded as 1000·class + id)");
    if (id > 0 && thing_set.count(s)) {
      auto& [cls, first] = object_class[size_t(id)];
      if (cls < 0) cls = s, first = v;
      require(cls == s, kWhere,
              inst_path + ": object id " + std::to_string(id) + " has thing class " + std::to_string(cls) +
                  " at vertex " + std::to_string(first) + " but class " + std::to_string(s) + " at vertex " +
                  std::to_string(v) + " (" + sem_path + "): one object must have one class");
      gt.gt_ids[v] = uint32_t(s * kLabelDivisor + id);
    }
  }
  if (fs::exists(seg_path)) {
    gt.segments = read_segments(seg_path, nv);
    gt.segments_file = seg_path;
  }
  return gt;
}

namespace {

bool is_synthetic_scene(const fs::path& d) {
  return fs::exists(d / "gt" / "points.bin") || (fs::exists(d / "points.bin") && fs::exists(d / "instance_mask.bin"));
}

}  // namespace

GtSplit list_gt_scenes(const std::string& root) {
  require(fs::is_directory(root), kWhere, root + ": not a directory");
  const fs::path r(root);
  GtSplit split;
  split.root = root;
  if (fs::is_directory(r / "points") && fs::is_directory(r / "instance_mask")) {
    split.layout = "processed";
    bool frame_folders = false;
    for (const auto& e : fs::directory_iterator(r / "points")) {
      if (e.is_directory()) frame_folders = true;
      if (e.is_regular_file() && e.path().extension() == ".bin") split.scenes.push_back(e.path().stem().string());
    }
    require(!split.scenes.empty() || !frame_folders, kWhere,
            root +
                ": points/ holds per-frame folders (points/<scene>/<i>.bin, ESAM's multi-view split), not the "
                "reconstructed scenes points/<scene>.bin that ground truth is read from");
    require(!split.scenes.empty(), kWhere, (r / "points").string() + ": no <scene>.bin files");
  } else {
    require(!is_synthetic_scene(r), kWhere,
            root + ": is one synthetic scene's ground truth, not a folder of scenes (evaluate it without --scenes)");
    split.layout = "synthetic";
    for (const auto& e : fs::directory_iterator(r))
      if (e.is_directory() && is_synthetic_scene(e.path())) split.scenes.push_back(e.path().filename().string());
    require(!split.scenes.empty(), kWhere,
            root +
                ": no scenes found (expected the ESAM processed layout points/<scene>.bin + instance_mask/ + "
                "semantic_mask/, or sub-folders <scene>/gt/ of synthetic scenes)");
  }
  std::sort(split.scenes.begin(), split.scenes.end());
  return split;
}

GroundTruth load_split_scene(const GtSplit& split, const std::string& scene, const GtOptions& options) {
  require(std::binary_search(split.scenes.begin(), split.scenes.end(), scene), kWhere,
          "no scene \"" + scene + "\" in the ground truth at " + split.root);
  if (split.layout == "processed") return load_scannet_gt(split.root, scene, options.label_set, options.stuff_ids);
  const fs::path d = fs::path(split.root) / scene;
  return load_synthetic_gt(fs::exists(d / "gt" / "points.bin") ? (d / "gt").string() : d.string(), options.stuff_ids);
}

GroundTruth load_ground_truth(const std::string& dir, const GtOptions& options) {
  require(fs::is_directory(dir), kWhere, dir + ": not a directory");
  if (!options.scene.empty()) return load_scannet_gt(dir, options.scene, options.label_set, options.stuff_ids);
  const fs::path d(dir);
  if (fs::exists(d / "gt" / "points.bin")) return load_synthetic_gt((d / "gt").string(), options.stuff_ids);
  if (fs::exists(d / "points.bin") && fs::exists(d / "instance_mask.bin"))
    return load_synthetic_gt(dir, options.stuff_ids);
  if (fs::is_directory(d / "points") && fs::is_directory(d / "instance_mask"))
    fail(kWhere, dir + ": looks like the ScanNet layout (points/, instance_mask/): give the scene with --scene");
  fail(kWhere, dir + ": no ground truth found (expected " + (d / "gt" / "points.bin").string() +
                   ", or points.bin and " + "instance_mask.bin in " + dir + ", or the ScanNet layout with --scene)");
}

}  // namespace esam::eval
