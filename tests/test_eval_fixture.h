#pragma once
// Writers of small hand-built evaluation inputs for the `esam eval` tests: a synthetic-scene gt/
// folder, an ESAM processed ScanNet root and an `esam run` result directory, in the shared formats,
// plus a splitmix64 generator for the randomised cases.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kernel_expect.h"
#include "test_rng.h"

namespace esam::test::eval_fixture {

// Expects an esam::Error whose message contains every one of the texts.
template <class F>
void expect_error_with(F&& f, std::initializer_list<std::string> texts) {
  const std::string msg = esam::test::error_of(f);
  ASSERT_FALSE(msg.empty()) << "no error; expected one mentioning " << *texts.begin();
  for (const std::string& t : texts)
    EXPECT_NE(msg.find(t), std::string::npos) << "message: " << msg << "\nmissing: " << t;
}

namespace fs = std::filesystem;

// A fresh empty directory under the test temp dir.
inline fs::path fresh_dir(const std::string& name) {
  fs::path d = fs::path(::testing::TempDir()) / ("esam_eval_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

inline void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

template <class T>
void write_bin(const fs::path& p, const std::vector<T>& v) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(T)));
}

using Xyz = std::array<float, 3>;

// V×6 float rows: xyz then a fixed grey.
inline std::vector<float> rows6(const std::vector<Xyz>& xyz) {
  std::vector<float> r;
  for (const Xyz& p : xyz) r.insert(r.end(), {p[0], p[1], p[2], 128.f, 128.f, 128.f});
  return r;
}

// Vertices on the x axis at x = v (exactly representable, so 1-NN distances are exact).
inline std::vector<Xyz> line_vertices(size_t n) {
  std::vector<Xyz> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = {float(i), 0.f, 0.f};
  return v;
}

// Classes of the hand-built synthetic scenes: 1 wall, 2 floor, 3 ceiling (stuff), 4 chair, 5 table.
inline const char* kClassesJson =
    R"({"names": {"1": "wall", "2": "floor", "3": "ceiling", "4": "chair", "5": "table"},
        "stuff": [1, 2, 3], "thing": [4, 5]})";

struct SyntheticGt {
  std::vector<Xyz> vertices;
  std::vector<int64_t> instance;  // ScanNet encoding
  std::vector<int64_t> semantic;
  std::vector<int64_t> segments;  // empty: no segments.json
  std::string classes_json = kClassesJson;
};

// Writes scene_dir/gt/{points.bin, instance_mask.bin, semantic_mask.bin, classes.json, segments.json}.
inline void write_synthetic_gt(const fs::path& scene_dir, const SyntheticGt& g) {
  const fs::path gt = scene_dir / "gt";
  write_bin(gt / "points.bin", rows6(g.vertices));
  write_bin(gt / "instance_mask.bin", g.instance);
  write_bin(gt / "semantic_mask.bin", g.semantic);
  write_text(gt / "classes.json", g.classes_json);
  if (!g.segments.empty()) write_text(gt / "segments.json", nlohmann::json{{"segIndices", g.segments}}.dump());
}

// Paints [begin, end) of a synthetic GT with one instance id and its class.
inline void paint(SyntheticGt& g, size_t begin, size_t end, int64_t id, int64_t cls) {
  for (size_t v = begin; v < end; ++v) {
    g.instance[v] = id;
    g.semantic[v] = cls;
  }
}

struct RunInstance {
  double score;
  int32_t label;
  std::vector<uint32_t> points;  // ascending
};

inline std::vector<uint32_t> iota(uint32_t begin, uint32_t end) {
  std::vector<uint32_t> v;
  for (uint32_t i = begin; i < end; ++i) v.push_back(i);
  return v;
}

// The instances.json document of a run (instances in the given order, offsets contiguous).
inline nlohmann::json run_json(size_t num_points, const std::vector<RunInstance>& insts) {
  nlohmann::json list = nlohmann::json::array();
  uint64_t offset = 0;
  for (size_t j = 0; j < insts.size(); ++j) {
    list.push_back({{"id", j + 1},
                    {"score", insts[j].score},
                    {"label", insts[j].label},
                    {"num_points", insts[j].points.size()},
                    {"offset", offset},
                    {"aabb", {0, 0, 0, 1, 1, 1}},
                    {"first_frame", 0},
                    {"last_frame", 3}});
    offset += insts[j].points.size();
  }
  return {{"format", "esam-vk-instances"},
          {"version", 1},
          {"num_points", num_points},
          {"points_file", "points.bin"},
          {"instance_points_file", "instance_points.bin"},
          {"instances", list}};
}

inline void write_run(const fs::path& dir, const std::vector<Xyz>& points, const std::vector<RunInstance>& insts) {
  fs::create_directories(dir);
  write_bin(dir / "points.bin", rows6(points));
  std::vector<uint32_t> all;
  for (const RunInstance& r : insts) all.insert(all.end(), r.points.begin(), r.points.end());
  write_bin(dir / "instance_points.bin", all);
  write_text(dir / "instances.json", run_json(points.size(), insts).dump(1));
}

using esam::test::SplitMix64;  // tests/test_rng.h

}  // namespace esam::test::eval_fixture
