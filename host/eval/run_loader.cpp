// Run-directory reader (see run_loader.h).
#include "eval/run_loader.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include "esam/error.h"
#include "eval/binary_file.h"

namespace esam::eval {
namespace {

constexpr const char* kWhere = "eval::load_run";

const nlohmann::json& key(const nlohmann::json& obj, const char* name, const std::string& what) {
  require(obj.is_object() && obj.contains(name), kWhere, what + " has no \"" + name + "\"");
  return obj.at(name);
}

std::string string_key(const nlohmann::json& obj, const char* name, const std::string& what) {
  const nlohmann::json& v = key(obj, name, what);
  require(v.is_string(), kWhere, what + " \"" + name + "\" is not a string");
  return v.get<std::string>();
}

}  // namespace

RunResult load_run(const std::string& dir) {
  namespace fs = std::filesystem;
  require(fs::is_directory(dir), kWhere, dir + ": not a directory");
  RunResult run;
  run.dir = dir;
  const std::string json_path = (fs::path(dir) / "instances.json").string();
  const nlohmann::json doc = read_json_file(json_path);
  require(doc.is_object(), kWhere, json_path + ": top level is not an object");
  require(string_key(doc, "format", json_path) == "esam-vk-instances", kWhere,
          json_path + ": \"format\" is not \"esam-vk-instances\"");
  require(json_integer(key(doc, "version", json_path), 0, INT32_MAX, json_path + " \"version\"") == 1, kWhere,
          json_path + ": unsupported \"version\" (this reader knows version 1)");

  // A run stopped by Ctrl-C is a valid run of fewer frames: scored, with a warning.
  const fs::path summary_path = fs::path(dir) / "summary.json";
  if (fs::is_regular_file(summary_path)) {
    std::ifstream in(summary_path);
    const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
    run.partial = summary.is_object() && summary.value("partial", false);
    if (run.partial) {
      const auto frames = summary.value("frames", nlohmann::json::object());
      std::fprintf(stderr, "esam eval: warning: %s is a partial run (stopped after %s of %s frames)\n", dir.c_str(),
                   frames.value("processed", nlohmann::json("?")).dump().c_str(),
                   frames.value("sequence", nlohmann::json("?")).dump().c_str());
    }
  }

  const std::string points_path = (fs::path(dir) / string_key(doc, "points_file", json_path)).string();
  const std::string index_path = (fs::path(dir) / string_key(doc, "instance_points_file", json_path)).string();
  const std::vector<float> points = read_binary_rows<float>(points_path, 6);
  const size_t np = points.size() / 6;
  const int64_t declared = json_integer(key(doc, "num_points", json_path), 0, INT64_MAX, json_path + " \"num_points\"");
  require(uint64_t(declared) == np, kWhere,
          json_path + ": \"num_points\" = " + std::to_string(declared) + " but " + points_path + " holds " +
              std::to_string(np) + " points");
  require(np <= std::numeric_limits<uint32_t>::max(), kWhere, points_path + ": too many points for uint32 indices");
  run.points_xyz.resize(3 * np);
  for (size_t p = 0; p < np; ++p)
    for (size_t d = 0; d < 3; ++d) {
      const float x = points[6 * p + d];
      require(std::isfinite(x), kWhere, points_path + ": point " + std::to_string(p) + " has a non-finite coordinate");
      run.points_xyz[3 * p + d] = x;
    }

  const std::vector<uint32_t> indices = read_binary_rows<uint32_t>(index_path, 1);
  const nlohmann::json& list = key(doc, "instances", json_path);
  require(list.is_array(), kWhere, json_path + ": \"instances\" is not an array");
  std::set<int64_t> seen_ids;
  std::vector<int64_t> holder_of_position(list.size(), -1);  // model_order → JSON index
  uint64_t covered = 0;
  double previous_score = std::numeric_limits<double>::infinity();
  for (size_t j = 0; j < list.size(); ++j) {
    const nlohmann::json& inst = list[j];
    const std::string what = json_path + " instance " + std::to_string(j);
    require(inst.is_object(), kWhere, what + " is not an object");
    const int64_t id = json_integer(key(inst, "id", what), INT64_MIN, INT64_MAX, what + " \"id\"");
    require(seen_ids.insert(id).second, kWhere, what + ": id " + std::to_string(id) + " repeats an earlier instance");
    const nlohmann::json& score = key(inst, "score", what);
    require(score.is_number(), kWhere, what + " \"score\" is not a number");
    const double s = score.get<double>();
    require(std::isfinite(s), kWhere, what + " \"score\" is not finite");
    require(s <= previous_score, kWhere,
            what + ": score " + std::to_string(s) +
                " above the previous instance's (instances must be in descending score order)");
    previous_score = s;
    const int32_t label = int32_t(json_integer(key(inst, "label", what), INT32_MIN, INT32_MAX, what + " \"label\""));
    const int64_t count = json_integer(key(inst, "num_points", what), 0, int64_t(np), what + " \"num_points\"");
    const int64_t offset = json_integer(key(inst, "offset", what), 0, INT64_MAX, what + " \"offset\"");
    require(uint64_t(offset) + uint64_t(count) <= indices.size(), kWhere,
            what + ": range [" + std::to_string(offset) + ", " + std::to_string(offset + count) + ") lies outside " +
                index_path + " (" + std::to_string(indices.size()) + " indices)");
    const nlohmann::json& aabb = key(inst, "aabb", what);
    // null entries are accepted: JSON writers turn a non-finite float (the box of an empty instance) into null.
    require(aabb.is_array() && aabb.size() == 6, kWhere, what + " \"aabb\" is not an array of 6 numbers");
    for (const nlohmann::json& v : aabb)
      require(v.is_number() || v.is_null(), kWhere, what + " \"aabb\" is not an array of 6 numbers");
    const int64_t first = json_integer(key(inst, "first_frame", what), 0, INT64_MAX, what + " \"first_frame\"");
    const int64_t last = json_integer(key(inst, "last_frame", what), 0, INT64_MAX, what + " \"last_frame\"");
    require(first <= last, kWhere, what + ": first_frame after last_frame");

    const bool has_order = inst.contains("model_order");
    if (j == 0) run.model_order_given = has_order;
    require(has_order == run.model_order_given, kWhere,
            what + (has_order ? " has" : " has no") + " \"model_order\" but instance 0 " +
                (has_order ? "has none" : "has one") + " (all instances or none must carry it)");
    uint32_t position = uint32_t(j);
    if (has_order) {
      const int64_t m = json_integer(inst["model_order"], 0, int64_t(list.size()) - 1, what + " \"model_order\"");
      require(holder_of_position[size_t(m)] < 0, kWhere,
              what + ": model_order " + std::to_string(m) + " repeats instance " +
                  std::to_string(holder_of_position[size_t(m)]) + "'s");
      holder_of_position[size_t(m)] = int64_t(j);
      position = uint32_t(m);
    }
    run.model_order.push_back(position);

    Prediction p;
    p.score = s;
    p.label = label;
    p.vertices.assign(indices.begin() + offset, indices.begin() + offset + count);
    for (size_t k = 0; k < p.vertices.size(); ++k) {
      require(p.vertices[k] < np, kWhere,
              what + ": point index " + std::to_string(p.vertices[k]) + " in " + index_path + " out of range (" +
                  std::to_string(np) + " points)");
      require(k == 0 || p.vertices[k] > p.vertices[k - 1], kWhere,
              what + ": point indices in " + index_path + " are not strictly ascending");
    }
    covered += uint64_t(count);
    run.predictions.push_back(std::move(p));
    run.instance_ids.push_back(id);
  }
  require(covered == indices.size(), kWhere,
          index_path + ": holds " + std::to_string(indices.size()) + " indices but the instances of " + json_path +
              " account for " + std::to_string(covered));
  return run;
}

std::vector<Prediction> predictions_in_model_order(const RunResult& run) {
  require(run.model_order.size() == run.predictions.size(), "eval::predictions_in_model_order",
          run.dir + ": model_order and predictions differ in length");
  std::vector<Prediction> out(run.predictions.size());
  std::vector<char> filled(out.size(), 0);
  for (size_t j = 0; j < run.predictions.size(); ++j) {
    const uint32_t m = run.model_order[j];
    require(m < out.size() && !filled[m], "eval::predictions_in_model_order",
            run.dir + ": model_order is not a permutation");
    filled[m] = 1;
    out[m] = run.predictions[j];
  }
  return out;
}

}  // namespace esam::eval
