// Synthetic scenes end to end: a small scene is written once and its files are checked against their
// definitions — determinism (bytes, any thread count), ground-truth consistency, the sensor model, the
// required object kinds, the trajectory and that io::open_sequence reads the layout.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "io/sequence.h"
#include "kernel_expect.h"
#include "synth/fake_sam.h"
#include "synth/trajectory.h"
#include "synth/writer.h"

namespace fs = std::filesystem;
using namespace esam;
using namespace esam::synth;
using esam::test::error_of;

namespace {

constexpr uint64_t kSeed = 20240613;
constexpr int kFrames = 5;

fs::path temp(const std::string& name) { return fs::path(::testing::TempDir()) / ("esam_synth_" + name); }

SynthOptions small_options(const fs::path& out) {
  SynthOptions o = resolve_options("small", {kFrames, std::nullopt, 0.01});
  o.out = out.string(), o.seed = kSeed;
  return o;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::map<std::string, std::string> all_files(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = read_bytes(e.path());
  return out;
}

nlohmann::json read_json(const fs::path& p) { return nlohmann::json::parse(read_bytes(p)); }

io::Pose read_pose(const fs::path& p) {
  std::istringstream s(read_bytes(p));
  io::Pose m{};
  for (double& v : m) s >> v;
  return m;
}

class SynthScene : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = temp("scene");
    fs::remove_all(dir_);
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    summary_ = write_scene(small_options(dir_));
    omp_set_num_threads(threads);
  }
  static fs::path dir_;
  static SynthSummary summary_;
};
fs::path SynthScene::dir_;
SynthSummary SynthScene::summary_;

}  // namespace

TEST_F(SynthScene, SameSeedGivesIdenticalBytesAtAnyThreadCount) {
  const fs::path again = temp("scene_again");
  fs::remove_all(again);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(2);
  write_scene(small_options(again));
  omp_set_num_threads(threads);
  const auto a = all_files(dir_), b = all_files(again);
  ASSERT_EQ(a.size(), b.size());
  for (const auto& [name, bytes] : a) {
    ASSERT_TRUE(b.count(name)) << name;
    EXPECT_TRUE(bytes == b.at(name)) << name << " differs";
  }
  // A different seed gives a different scene.
  const fs::path other = temp("scene_other");
  fs::remove_all(other);
  SynthOptions o = small_options(other);
  o.seed = kSeed + 1, o.frames = 1;
  write_scene(o);
  EXPECT_NE(read_bytes(other / "gt" / "points.bin"), a.at("gt/points.bin"));
}

TEST_F(SynthScene, LayoutIsReadableByOpenSequence) {
  const io::Sequence seq = io::open_sequence(dir_.string());
  EXPECT_EQ(seq.format, "esam");
  ASSERT_EQ(seq.frames.size(), size_t(kFrames));
  const io::Intrinsics K = scaled_intrinsics(320, 240);
  EXPECT_NEAR(seq.K.fx, 288.9353025, 1e-6);
  EXPECT_NEAR(seq.K.fy, 288.9353025, 1e-6);
  EXPECT_NEAR(seq.K.cx, 159.5, 1e-9);
  EXPECT_NEAR(seq.K.cy, 119.5, 1e-9);
  EXPECT_NEAR(K.fx, 577.870605 / 2, 1e-12);
  for (size_t i = 0; i < seq.frames.size(); ++i) {
    const io::RgbdImages im = io::read_images(seq.frames[i]);
    EXPECT_EQ(im.width, 320);
    EXPECT_EQ(im.height, 240);
    for (const char* d : {"instance", "part", "semantic"})
      EXPECT_TRUE(fs::exists(dir_ / "gt/frames" / d / (std::to_string(i) + ".png")));
    EXPECT_TRUE(fs::is_directory(dir_ / "masks" / "sam-like" / std::to_string(i)));
  }
  const auto scene = read_json(dir_ / "gt" / "scene.json");
  EXPECT_EQ(scene["seed"].get<uint64_t>(), kSeed);
  EXPECT_EQ(scene["frames"].get<int>(), kFrames);
  EXPECT_EQ(scene["size"], nlohmann::json({320, 240}));
}

TEST_F(SynthScene, GroundTruthFilesAgree) {
  const auto objects = read_json(dir_ / "gt" / "objects.json")["objects"];
  std::map<int, nlohmann::json> by_instance;
  for (const auto& o : objects) by_instance[o["instance"].get<int>()] = o;
  const std::string inst_bytes = read_bytes(dir_ / "gt" / "instance_mask.bin");
  const std::string sem_bytes = read_bytes(dir_ / "gt" / "semantic_mask.bin");
  const std::string pts_bytes = read_bytes(dir_ / "gt" / "points.bin");
  const size_t V = inst_bytes.size() / 8;
  ASSERT_EQ(V, summary_.vertices);
  ASSERT_EQ(sem_bytes.size(), V * 8);
  ASSERT_EQ(pts_bytes.size(), V * 24);
  const auto segments = read_json(dir_ / "gt" / "segments.json")["segIndices"];
  ASSERT_EQ(segments.size(), V);
  std::vector<int64_t> inst(V), sem(V);
  std::memcpy(inst.data(), inst_bytes.data(), V * 8);
  std::memcpy(sem.data(), sem_bytes.data(), V * 8);
  std::map<int64_t, size_t> count;
  for (size_t v = 0; v < V; ++v) {
    if (inst[v]) {
      ++count[inst[v]];
      ASSERT_EQ(inst[v] / 1000, sem[v]);
      ASSERT_GE(sem[v], 4);
    } else {
      ASSERT_TRUE(sem[v] >= 1 && sem[v] <= 3) << "vertex " << v;
    }
  }
  for (const auto& o : objects) {
    EXPECT_EQ(o["id"].get<int64_t>(), 1000 * o["class_id"].get<int64_t>() + o["instance"].get<int64_t>());
    EXPECT_EQ(count[o["id"].get<int64_t>()], o["num_vertices"].get<size_t>()) << o["name"];
  }
  EXPECT_EQ(count.size(), objects.size());
  const auto classes = read_json(dir_ / "gt" / "classes.json");
  EXPECT_EQ(classes["stuff"], nlohmann::json({1, 2, 3}));
  EXPECT_EQ(classes["names"]["1"], "wall");

  // Per frame: every instance / part id exists, parts belong to the pixel's instance, and the visibility
  // table counts the instance image.
  std::map<int, int> part_owner;  // part id → instance (0 stuff)
  for (const auto& o : objects)
    for (const auto& p : o["parts"]) part_owner[p["id"].get<int>()] = o["instance"].get<int>();
  const auto stuff_parts = read_json(dir_ / "gt" / "scene.json")["stuff_parts"];
  for (const auto& p : stuff_parts) part_owner[p["part"].get<int>()] = 0;
  std::ifstream csv(dir_ / "gt" / "visibility.csv");
  std::string line;
  std::getline(csv, line);
  ASSERT_EQ(line, "frame,instance,visible_pixels");
  std::map<std::pair<int, int>, long> table;
  while (std::getline(csv, line)) {
    int f, i;
    long n;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%d,%ld", &f, &i, &n), 3) << line;
    table[{f, i}] = n;
  }
  EXPECT_EQ(table.size(), objects.size() * kFrames);
  for (int f = 0; f < kFrames; ++f) {
    const std::string i = std::to_string(f);
    const cv::Mat in = cv::imread((dir_ / "gt/frames/instance" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat pa = cv::imread((dir_ / "gt/frames/part" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat se = cv::imread((dir_ / "gt/frames/semantic" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    ASSERT_EQ(in.type(), CV_16UC1);
    ASSERT_EQ(pa.type(), CV_16UC1);
    ASSERT_EQ(se.type(), CV_8UC1);
    std::map<int, long> pixels;
    for (int k = 0; k < in.rows * in.cols; ++k) {
      const int id = in.ptr<uint16_t>()[k], part = pa.ptr<uint16_t>()[k], cls = se.data[k];
      ASSERT_TRUE(part_owner.count(part)) << "frame " << f << ": part " << part << " not listed";
      ASSERT_EQ(part_owner[part], id) << "frame " << f << " pixel " << k;
      if (id) {
        ASSERT_TRUE(by_instance.count(id)) << "frame " << f << ": instance " << id << " not in objects.json";
        ASSERT_EQ(by_instance[id]["class_id"].get<int>(), cls);
        ++pixels[id];
      } else {
        ASSERT_TRUE(cls >= 1 && cls <= 3);
      }
    }
    for (const auto& [id, o] : by_instance)
      EXPECT_EQ(table[std::make_pair(f, id)], pixels[id]) << "frame " << f << " instance " << id;
  }
}

TEST_F(SynthScene, InstancePixelsBackProjectOntoTheirObject) {
  const Scene scene = build_scene(kSeed);
  const io::Sequence seq = io::open_sequence(dir_.string());
  size_t checked = 0;
  for (int f = 0; f < kFrames; ++f) {
    const std::string i = std::to_string(f);
    const io::Pose pose = read_pose(dir_ / "gt/pose" / (i + ".txt"));  // the true pose, not the noised input
    const io::RgbdImages im = io::read_images(seq.frames[f]);
    const cv::Mat in = cv::imread((dir_ / "gt/frames/instance" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    for (int v = 0; v < im.height; ++v)
      for (int u = 0; u < im.width; ++u) {
        const size_t k = size_t(v) * im.width + u;
        const int id = in.ptr<uint16_t>()[k];
        if (!id || !im.depth[k]) continue;
        const double z = im.depth[k] * 1e-3, x = (u - seq.K.cx) / seq.K.fx, y = (v - seq.K.cy) / seq.K.fy;
        const Vec3 pc{x * z, y * z, z};
        const Vec3 pw{pose[0] * pc.x + pose[1] * pc.y + pose[2] * pc.z + pose[3],
                      pose[4] * pc.x + pose[5] * pc.y + pose[6] * pc.z + pose[7],
                      pose[8] * pc.x + pose[9] * pc.y + pose[10] * pc.z + pose[11]};
        double dist = 1e30;
        for (int pi : scene.objects[id - 1].parts) dist = std::min(dist, surface_distance(scene.parts[pi].prim, pw));
        // Depth noise (clamped at 3σ) and 1 mm quantisation move the point along its ray.
        const double tol = (3.05 * depth_sigma(z) + 0.0006) * std::sqrt(x * x + y * y + 1);
        ASSERT_LE(dist, tol) << "frame " << f << " pixel (" << u << ", " << v << ") instance " << id;
        ++checked;
      }
  }
  EXPECT_GT(checked, size_t(kFrames) * 1000);
}

TEST_F(SynthScene, OracleMasksAreTheGroundTruthRegions) {
  for (int f = 0; f < kFrames; ++f) {
    const std::string i = std::to_string(f);
    const cv::Mat in = cv::imread((dir_ / "gt/frames/instance" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat se = cv::imread((dir_ / "gt/frames/semantic" / (i + ".png")).string(), cv::IMREAD_UNCHANGED);
    std::multiset<std::string> want, got;
    std::set<int> ids, stuff;
    for (int k = 0; k < in.rows * in.cols; ++k)
      (in.ptr<uint16_t>()[k] ? ids.insert(in.ptr<uint16_t>()[k]) : stuff.insert(se.data[k]));
    for (int id : ids) {
      std::string m(size_t(in.rows * in.cols), '\0');
      for (int k = 0; k < in.rows * in.cols; ++k) m[k] = in.ptr<uint16_t>()[k] == id ? char(255) : 0;
      want.insert(m);
    }
    for (int c : stuff) {
      std::string m(size_t(in.rows * in.cols), '\0');
      for (int k = 0; k < in.rows * in.cols; ++k) m[k] = (!in.ptr<uint16_t>()[k] && se.data[k] == c) ? char(255) : 0;
      want.insert(m);
    }
    const fs::path mdir = dir_ / "masks/oracle" / i;
    size_t n = 0;
    for (const auto& e : fs::directory_iterator(mdir)) {
      (void)e;
      ++n;
    }
    for (size_t k = 0; k < n; ++k) {
      const cv::Mat m = cv::imread((mdir / (std::to_string(k) + ".png")).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(m.empty()) << "masks are numbered 0..n-1";
      ASSERT_EQ(m.type(), CV_8UC1);
      got.insert(std::string(reinterpret_cast<const char*>(m.data), m.total()));
    }
    EXPECT_TRUE(got == want) << "frame " << f << ": " << got.size() << " oracle masks, " << want.size()
                             << " GT regions";
    // The noisy presets write binary masks of the right size too.
    for (const char* preset : {"sam-like", "fastsam-like"})
      for (const auto& e : fs::directory_iterator(dir_ / "masks" / preset / i)) {
        const cv::Mat m = cv::imread(e.path().string(), cv::IMREAD_UNCHANGED);
        ASSERT_EQ(m.type(), CV_8UC1);
        ASSERT_EQ(m.size(), in.size());
        for (size_t k = 0; k < m.total(); ++k) ASSERT_TRUE(m.data[k] == 0 || m.data[k] == 255);
      }
  }
}

TEST_F(SynthScene, SceneHasTheRequiredObjectKinds) {
  const auto objects = read_json(dir_ / "gt" / "objects.json")["objects"];
  ASSERT_GE(objects.size(), 6u);
  ASSERT_LE(objects.size(), 15u);
  std::map<std::string, std::vector<nlohmann::json>> by_name, by_role;
  for (const auto& o : objects) by_name[o["name"]].push_back(o), by_role[o["role"]].push_back(o);
  for (const char* n : {"chair", "table", "shelf", "desk", "monitor", "sofa", "poster", "ball"})
    EXPECT_TRUE(by_name.count(n)) << n;
  // Two identical chairs: same box size and parts.
  ASSERT_EQ(by_role["identical"].size(), 2u);
  const auto &c0 = by_role["identical"][0]["aabb"], &c1 = by_role["identical"][1]["aabb"];
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(c0[a + 3].get<double>() - c0[a].get<double>(), c1[a + 3].get<double>() - c1[a].get<double>(), 1e-9);
  // (num_vertices counts only the observed surface, which differs between the two.)
  EXPECT_EQ(by_role["identical"][0]["parts"].size(), by_role["identical"][1]["parts"].size());
  EXPECT_GE(by_name["chair"][0]["parts"].size(), 6u);  // seat, back, 4 legs
  // Contact: the box on the table rests on its top.
  const double table_top = by_name["table"][0]["aabb"][5].get<double>();
  bool box_on_table = false;
  for (const auto& b : by_name["box"]) box_on_table |= std::abs(b["aabb"][2].get<double>() - table_top) < 1e-9;
  EXPECT_TRUE(box_on_table);
  EXPECT_GE(by_role["contact"].size(), 3u);
  // Thin poster (≤ 2 cm), tiny ball (< 100 mesh vertices, but some).
  const auto& pa = by_role["thin"].at(0)["aabb"];
  EXPECT_LE(std::min({pa[3].get<double>() - pa[0].get<double>(), pa[4].get<double>() - pa[1].get<double>(),
                      pa[5].get<double>() - pa[2].get<double>()}),
            0.02);
  const size_t tiny = by_role["tiny"].at(0)["num_vertices"].get<size_t>();
  EXPECT_GT(tiny, 0u);
  EXPECT_LT(tiny, 100u);
  ASSERT_EQ(by_role["large"].size(), 1u);
}

TEST(SynthTrajectory, RevisitsOcclusionPartialViewsAndTheLargeObjectIsNeverWhole) {
  for (const uint64_t seed : {kSeed, uint64_t(1), uint64_t(2)})
    for (bool fast : {false, true}) {
      SCOPED_TRACE("seed " + std::to_string(seed) + (fast ? " fast" : " default"));
      const Scene scene = build_scene(seed);
      const int frames = 60, w = 80, h = 60;
      const auto poses = make_trajectory(scene, frames, fast, seed);
      ASSERT_EQ(poses.size(), size_t(frames));
      const io::Intrinsics K = scaled_intrinsics(w, h);
      const Object *table = nullptr, *sofa = nullptr;
      for (const auto& o : scene.objects) {
        if (o.name == "table") table = &o;
        if (o.role == "large") sofa = &o;
      }
      ASSERT_TRUE(table && sofa);
      std::vector<bool> table_seen, cut(scene.objects.size()), whole(scene.objects.size());
      bool occluded = false;
      double max_step = 0, max_turn = 0;
      int sofa_seen = 0;
      for (int f = 0; f < frames; ++f) {
        const CameraPose& c = poses[f];
        EXPECT_GE(c.centre.z, 1.2 - 1e-9);
        EXPECT_LE(c.centre.z, 1.6 + 1e-9);
        if (f) max_step = std::max(max_step, length(c.centre - poses[f - 1].centre));
        for (const auto& part : scene.parts)  // the camera is never inside or grazing a solid
          ASSERT_FALSE(inside(part.prim, c.centre, 0) || surface_distance(part.prim, c.centre) < 0.15)
              << "frame " << f << ": " << part.name;
        if (f)
          max_turn = std::max(max_turn, std::acos(std::min(1.0, dot(c.forward, poses[f - 1].forward))) * 180 / M_PI);
        const RenderedFrame r = render(scene, c, K, w, h);
        bool seen = false, sofa_here = false;
        for (int p : r.part) {
          seen |= p >= 0 && scene.parts[p].object == table - scene.objects.data();
          sofa_here |= p >= 0 && scene.parts[p].object == sofa - scene.objects.data();
        }
        table_seen.push_back(seen);
        sofa_seen += sofa_here;
        // Per object: cut by the image border (visible and touching it) or whole (visible, not touching).
        std::vector<bool> visible(scene.objects.size()), at_border(scene.objects.size());
        int table_u0 = w, table_u1 = -1, table_v0 = h, table_v1 = -1;
        for (int v = 0; v < h; ++v)
          for (int u = 0; u < w; ++u) {
            const int p = r.part[size_t(v) * w + u];
            const int o = p >= 0 ? scene.parts[p].object : -1;
            if (o < 0) continue;
            visible[o] = true;
            if (u == 0 || v == 0 || u == w - 1 || v == h - 1) at_border[o] = true;
            if (&scene.objects[o] == table)
              table_u0 = std::min(table_u0, u), table_u1 = std::max(table_u1, u), table_v0 = std::min(table_v0, v),
              table_v1 = std::max(table_v1, v);
          }
        for (size_t o = 0; o < scene.objects.size(); ++o) {
          if (visible[o] && at_border[o]) cut[o] = true;
          if (visible[o] && !at_border[o]) whole[o] = true;
        }
        // Occlusion: lamp pixels inside the table's image extent.
        for (int v = table_v0; v <= table_v1; ++v)
          for (int u = table_u0; u <= table_u1; ++u) {
            const int p = r.part[size_t(v) * w + u];
            occluded |= p >= 0 && scene.objects[size_t(std::max(scene.parts[p].object, 0))].role == "occluder" &&
                        scene.parts[p].object >= 0;
          }
        // Never whole: some corner of the sofa's box is behind the camera or outside the image.
        bool outside = false;
        for (int k = 0; k < 8; ++k) {
          const Vec3 x{k & 1 ? sofa->aabb.hi.x : sofa->aabb.lo.x, k & 2 ? sofa->aabb.hi.y : sofa->aabb.lo.y,
                       k & 4 ? sofa->aabb.hi.z : sofa->aabb.lo.z};
          const Vec3 d = x - c.centre;
          const double zc = dot(d, c.forward), u = K.fx * dot(d, c.right) / zc + K.cx,
                       v = K.fy * dot(d, c.down) / zc + K.cy;
          outside |= zc <= 0 || u < -0.5 || v < -0.5 || u > w - 0.5 || v > h - 0.5;
        }
        EXPECT_TRUE(outside) << "frame " << f << " sees the whole sofa";
      }
      EXPECT_GT(sofa_seen, 5);
      EXPECT_TRUE(occluded) << "the lamp never hides part of the table";
      size_t partial_then_whole = 0;
      for (size_t o = 0; o < scene.objects.size(); ++o) partial_then_whole += cut[o] && whole[o];
      EXPECT_GE(partial_then_whole, 3u) << "objects cut by the border in some frames and whole in others";
      // The table is seen, leaves the view for ≥ 10 frames, and is seen again.
      int first = -1, last = -1, longest_gap = 0, gap = 0;
      for (int f = 0; f < frames; ++f) {
        if (table_seen[f]) {
          if (first < 0) first = f;
          if (first >= 0 && gap > longest_gap && last >= 0) longest_gap = gap;
          last = f, gap = 0;
        } else {
          ++gap;
        }
      }
      EXPECT_GE(longest_gap, 10) << (fast ? "fast" : "default");
      if (!fast) {  // ESAM's processed-frame baseline is ~10–25 cm and 5–15°; the path keeps near it
        EXPECT_LT(max_step, 0.35);
        EXPECT_LT(max_turn, 30.0);
      }
    }
}

TEST(SynthSensor, HolesNoiseAndRange) {
  const Scene scene = build_scene(kSeed);
  const auto poses = make_trajectory(scene, 6, false, kSeed);
  const int w = 160, h = 120;
  const io::Intrinsics K = scaled_intrinsics(w, h);
  SensorModel m;
  size_t holes = 0, grazing = 0, edges = 0, valid = 0;
  for (int f = 0; f < 6; ++f) {
    const RenderedFrame r = render(scene, poses[f], K, w, h);
    const SensorFrame s = apply_sensor(r, m, uint64_t(f) + 99);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const size_t i = size_t(v) * w + u;
        const uint16_t d = s.depth_mm[i];
        ASSERT_LE(d, uint16_t(m.max_range * 1000));
        if (r.cos_incidence[i] < std::cos(m.grazing_deg * M_PI / 180)) {
          ++grazing;
          ASSERT_EQ(d, 0) << "grazing pixel has depth";
        }
        // The far side of a depth discontinuity (1 px rim) has no depth.
        bool rim = false;
        for (int dv = -1; dv <= 1; ++dv)
          for (int du = -1; du <= 1; ++du) {
            const int x = u + du, y = v + dv;
            if ((du || dv) && x >= 0 && y >= 0 && x < w && y < h && r.depth[size_t(y) * w + x] > 0 &&
                r.depth[i] - r.depth[size_t(y) * w + x] > m.edge_jump + 0.02 * r.depth[i])
              rim = true;
          }
        if (rim) {
          ++edges;
          EXPECT_EQ(d, 0);
        }
        if (!d) {
          ++holes;
          continue;
        }
        ++valid;
        ASSERT_LE(std::abs(d * 1e-3 - r.depth[i]), 3 * depth_sigma(r.depth[i]) + 0.0005 + 1e-6);
      }
    // Colour is noised but close to the clean render, within the exposure range.
    double err = 0;
    for (size_t k = 0; k < s.rgb.size(); ++k) err += std::abs(s.rgb[k] - std::min(255.0, 255 * s.exposure * r.rgb[k]));
    EXPECT_LT(err / s.rgb.size(), 4.0);
    EXPECT_GE(s.exposure, 0.75);
    EXPECT_LE(s.exposure, 1.25);
  }
  EXPECT_GT(grazing, 0u);
  EXPECT_GT(edges, 0u);
  EXPECT_GT(holes, valid / 200);  // holes present
  EXPECT_GT(valid, holes);        // but most pixels have depth
}

TEST(SynthErrors, BadOptionsAndOutputFolders) {
  EXPECT_NE(error_of([] {
              resolve_options("small", {0, std::nullopt, std::nullopt});
            }).find("at least 1"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::string("320by240"), std::nullopt});
            }).find("--size"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::string("8x8"), std::nullopt});
            }).find("16..4096"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::string("x240"), std::nullopt});
            }).find("WxH"),
            std::string::npos);
  EXPECT_NE(error_of([] { resolve_options("huge", {}); }).find("unknown preset"), std::string::npos);
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::nullopt, -0.1});
            }).find("--pose-noise"),
            std::string::npos);
  EXPECT_NE(error_of([] { mask_preset("sam"); }).find("unknown mask preset"), std::string::npos);
  EXPECT_EQ(parse_size("320x240"), std::make_pair(320, 240));

  const fs::path out = temp("busy");
  fs::remove_all(out);
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "user data";
  SynthOptions o = resolve_options("small", {1, std::string("32x24"), std::nullopt});
  o.out = out.string();
  const std::string e = error_of([&] { write_scene(o); });
  EXPECT_NE(e.find("not empty"), std::string::npos) << e;
  EXPECT_NE(e.find(out.string()), std::string::npos) << e;
  o.force = true;
  write_scene(o);
  EXPECT_TRUE(fs::exists(out / "keep.txt"));  // --force replaces only the generator's entries
  EXPECT_TRUE(fs::exists(out / "depth" / "0.png"));
  std::ofstream(out / "file") << "x";
  o.out = (out / "file").string();
  EXPECT_NE(error_of([&] { write_scene(o); }).find("not a folder"), std::string::npos);
}

TEST(SynthTrajectory, PoseNoiseDriftsOnlyTheInputPoses) {
  const Scene scene = build_scene(kSeed);
  std::vector<io::Pose> truth;
  for (const auto& c : make_trajectory(scene, 60, false, kSeed)) truth.push_back(c.matrix());
  EXPECT_EQ(add_pose_noise(truth, 0, kSeed), truth);
  const auto noisy = add_pose_noise(truth, 0.02, kSeed);
  ASSERT_EQ(noisy.size(), truth.size());
  double max_shift = 0;
  for (size_t f = 0; f < truth.size(); ++f) {
    const io::Pose& p = noisy[f];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {  // the rotation stays orthonormal
        double d = 0;
        for (int k = 0; k < 3; ++k) d += p[a * 4 + k] * p[b * 4 + k];
        ASSERT_NEAR(d, a == b ? 1 : 0, 1e-12);
      }
    EXPECT_EQ(p[12], 0);
    EXPECT_EQ(p[15], 1);
    max_shift = std::max(max_shift, std::hypot(p[3] - truth[f][3], p[7] - truth[f][7], p[11] - truth[f][11]));
  }
  EXPECT_GT(max_shift, 0.004);  // a drift of about 2 cm, not a jump of metres
  EXPECT_LT(max_shift, 0.1);
}

TEST_F(SynthScene, InputPosesAreNoisedAndTruePosesKept) {
  const Scene scene = build_scene(kSeed);
  const auto cams = make_trajectory(scene, kFrames, false, kSeed);
  size_t differ = 0;
  for (int f = 0; f < kFrames; ++f) {
    const io::Pose t = read_pose(dir_ / "gt/pose" / (std::to_string(f) + ".txt"));
    EXPECT_EQ(t, cams[f].matrix()) << "gt pose round-trips exactly (%.17g)";
    differ += read_pose(dir_ / "pose" / (std::to_string(f) + ".txt")) != t;
  }
  EXPECT_EQ(differ, size_t(kFrames));  // written with --pose-noise 0.01
}

// --laps walks the path back and forth: lap boundaries put the camera back at the path's ends (the eye
// follows the path exactly; only the look-at jitter is drawn per frame), one lap is the single pass, and
// the laps are validated.
TEST(SynthTrajectory, LapsWalkThePathBackAndForth) {
  const Scene scene = build_scene(kSeed);
  const auto one = make_trajectory(scene, 31, false, kSeed), single = make_trajectory(scene, 31, false, kSeed, 1);
  for (int f = 0; f < 31; ++f) EXPECT_EQ(one[f].centre.x, single[f].centre.x) << f;
  const auto laps = make_trajectory(scene, 31, false, kSeed, 3);  // t = f / 30: laps end at frames 10, 20, 30
  auto same_eye = [](const CameraPose& a, const CameraPose& b) {
    return std::abs(a.centre.x - b.centre.x) < 1e-9 && std::abs(a.centre.y - b.centre.y) < 1e-9 &&
           std::abs(a.centre.z - b.centre.z) < 1e-9;
  };
  EXPECT_TRUE(same_eye(laps[0], one[0]));    // lap 1 starts at the path's start
  EXPECT_TRUE(same_eye(laps[10], one[30]));  // and ends at its end, where lap 2 turns back
  EXPECT_TRUE(same_eye(laps[20], one[0]));   // lap 2 ends at the start
  EXPECT_TRUE(same_eye(laps[30], one[30]));  // lap 3 ends at the end
  EXPECT_TRUE(same_eye(laps[5], laps[15]));  // lap 2 retraces lap 1
  EXPECT_FALSE(same_eye(laps[5], laps[10]));
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::nullopt, std::nullopt, 0});
            }).find("--laps"),
            std::string::npos);
  EXPECT_NE(error_of([] {
              resolve_options("small", {std::nullopt, std::nullopt, std::nullopt, 9});
            }).find("frame per lap"),
            std::string::npos);
  EXPECT_EQ(resolve_options("small", {std::nullopt, std::nullopt, std::nullopt, 8}).laps, 8);
}
