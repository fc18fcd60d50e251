#include "output/run_files.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "output/atomic_file.h"

namespace esam::output {

static_assert(std::endian::native == std::endian::little, "the run-directory files are little-endian");

namespace {

template <class T>
std::string_view as_bytes(const std::vector<T>& v) {
  return {reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T)};
}

std::string read_whole(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

std::string points_bytes(const Scene& scene) {
  require(scene.points.size() % 6 == 0, "points_bytes", "points are not P × 6");
  return std::string(as_bytes(scene.points));
}

InstanceFiles instances_bytes(const Scene& scene) {
  std::vector<uint32_t> flat;
  nlohmann::json list = nlohmann::json::array();
  for (const auto& inst : scene.instances) {
    list.push_back({{"id", inst.id},
                    {"score", inst.score},
                    {"label", inst.label},
                    {"num_points", inst.points.size()},
                    {"offset", flat.size()},
                    {"aabb", inst.aabb},
                    {"box", inst.box},
                    {"first_frame", inst.first_frame},
                    {"last_frame", inst.last_frame},
                    {"model_order", inst.model_order}});
    flat.insert(flat.end(), inst.points.begin(), inst.points.end());
  }
  const nlohmann::json doc = {{"format", "esam-vk-instances"},
                              {"version", 1},
                              {"num_points", scene.num_points()},
                              {"points_file", "points.bin"},
                              {"instance_points_file", "instance_points.bin"},
                              {"instances", list}};
  return {std::string(as_bytes(flat)), doc.dump(1) + "\n"};
}

void write_points_bin(const std::string& path, const Scene& scene) { write_file_atomic(path, points_bytes(scene)); }

void write_instances(const std::string& dir, const Scene& scene) {
  const InstanceFiles f = instances_bytes(scene);
  write_file_atomic(dir + "/instance_points.bin", f.instance_points_bin);
  write_file_atomic(dir + "/instances.json", f.instances_json);
}

Scene read_run_directory(const std::string& dir) {
  const std::string json_path = dir + "/instances.json";
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(read_whole(json_path));
  } catch (const nlohmann::json::exception& e) {
    fail(json_path, std::string("not valid JSON: ") + e.what());
  }
  require(doc.value("format", "") == "esam-vk-instances" && doc.value("version", 0) == 1, json_path.c_str(),
          "not an esam-vk-instances version 1 file");
  Scene scene;
  const std::string points_path = dir + "/" + doc.at("points_file").get<std::string>();
  const std::string pts = read_whole(points_path);
  require(pts.size() % 24 == 0, points_path.c_str(),
          "size " + std::to_string(pts.size()) + " is not a multiple of 24 bytes");
  scene.points.resize(pts.size() / 4);
  if (!pts.empty()) std::memcpy(scene.points.data(), pts.data(), pts.size());
  require(doc.at("num_points").get<size_t>() == scene.num_points(), json_path.c_str(),
          "num_points differs from points.bin");
  const std::string idx_path = dir + "/" + doc.at("instance_points_file").get<std::string>();
  const std::string idx = read_whole(idx_path);
  require(idx.size() % 4 == 0, idx_path.c_str(), "size is not a multiple of 4 bytes");
  std::vector<uint32_t> flat(idx.size() / 4);
  if (!idx.empty()) std::memcpy(flat.data(), idx.data(), idx.size());
  for (const auto& j : doc.at("instances")) {
    SceneInstance inst;
    inst.model_order =
        j.contains("model_order") ? j.at("model_order").get<uint32_t>() : uint32_t(scene.instances.size());
    inst.id = j.at("id");
    inst.score = j.at("score");
    inst.label = j.at("label");
    inst.aabb = j.at("aabb");
    if (j.contains("box")) inst.box = j.at("box");
    inst.first_frame = j.at("first_frame");
    inst.last_frame = j.at("last_frame");
    const size_t off = j.at("offset"), n = j.at("num_points");
    require(off + n <= flat.size(), idx_path.c_str(), "instance " + std::to_string(inst.id) + " runs past the end");
    inst.points.assign(flat.begin() + off, flat.begin() + off + n);
    for (size_t i = 0; i < n; ++i) {
      require(inst.points[i] < scene.num_points(), idx_path.c_str(), "index beyond points.bin");
      require(i == 0 || inst.points[i - 1] < inst.points[i], idx_path.c_str(), "indices not sorted ascending");
    }
    scene.instances.push_back(std::move(inst));
  }
  return scene;
}

}  // namespace esam::output
