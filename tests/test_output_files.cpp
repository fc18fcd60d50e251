// The run-directory writers (points.bin, instance_points.bin, instances.json, instances.ply, render.png)
// on hand-built scenes: exact round trips, the PLY layout byte by byte, render pixels, atomic writes.
#include <algorithm>
#include <cstring>

#include <sys/wait.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "harness.h"
#include "kernel_expect.h"
#include "output/atomic_file.h"
#include "output/ply_writer.h"
#include "output/render.h"
#include "output/run_files.h"
#include "test_session_scene.h"

using namespace esam;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("esam_test_output_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Random points in two clusters; instance 0 covers cluster A, instance 1 cluster B plus a few shared.
output::Scene random_scene(uint64_t seed, size_t P = 997) {
  test::SplitMix64 rng{seed};
  output::Scene s;
  for (size_t p = 0; p < P; ++p) {
    const bool b = p % 2;
    s.points.insert(s.points.end(), {rng.range(b ? 2 : -2, b ? 3 : -1), rng.range(0, 1), rng.range(0, 0.5),
                                     rng.range(0, 255), rng.range(0, 255), rng.range(0, 255)});
  }
  output::SceneInstance a, c;
  a.id = 4, a.score = 0.9f, a.first_frame = 0, a.last_frame = 3;
  c.id = 1, c.score = 0.4f, c.label = 2, c.first_frame = 1, c.last_frame = 2;
  for (uint32_t p = 0; p < P; ++p) {
    if (p % 2 == 0 && rng.unit() < 0.8) a.points.push_back(p);
    if ((p % 2 == 1 && rng.unit() < 0.7) || p % 97 == 0) c.points.push_back(p);
  }
  for (auto* i : {&a, &c}) {
    i->aabb = {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
    for (uint32_t p : i->points)
      for (int x = 0; x < 3; ++x)
        i->aabb[size_t(x)] = std::min(i->aabb[size_t(x)], s.points[6 * p + x]),
        i->aabb[size_t(x) + 3] = std::max(i->aabb[size_t(x) + 3], s.points[6 * p + x]);
    i->box = i->aabb;
  }
  s.instances = {a, c};
  return s;
}

}  // namespace

TEST(OutputRunFiles, RoundTripIsExact) {
  const auto dir = temp_dir("roundtrip");
  const auto scene = random_scene(1);
  output::write_points_bin(dir + "/points.bin", scene);
  output::write_instances(dir, scene);
  EXPECT_EQ(fs::file_size(dir + "/points.bin"), scene.points.size() * 4);
  const auto back = output::read_run_directory(dir);
  test::expect_equal(back.points, scene.points, "points");
  ASSERT_EQ(back.instances.size(), 2u);
  for (size_t j = 0; j < 2; ++j) {
    EXPECT_EQ(back.instances[j].id, scene.instances[j].id);
    EXPECT_EQ(back.instances[j].points, scene.instances[j].points);
    EXPECT_EQ(back.instances[j].score, scene.instances[j].score);
    EXPECT_EQ(back.instances[j].label, scene.instances[j].label);
    EXPECT_EQ(back.instances[j].aabb, scene.instances[j].aabb);
    EXPECT_EQ(back.instances[j].first_frame, scene.instances[j].first_frame);
    EXPECT_EQ(back.instances[j].last_frame, scene.instances[j].last_frame);
  }
  // The JSON fields of the shared format.
  const auto doc = nlohmann::json::parse(slurp(dir + "/instances.json"));
  EXPECT_EQ(doc["format"], "esam-vk-instances");
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["num_points"], scene.num_points());
  EXPECT_EQ(doc["points_file"], "points.bin");
  EXPECT_EQ(doc["instance_points_file"], "instance_points.bin");
  EXPECT_EQ(doc["instances"][1]["offset"], scene.instances[0].points.size());
  EXPECT_EQ(fs::file_size(dir + "/instance_points.bin"),
            4 * (scene.instances[0].points.size() + scene.instances[1].points.size()));
  fs::remove_all(dir);
}

TEST(OutputRunFiles, MalformedFilesAreErrorsNamingTheFile) {
  const auto dir = temp_dir("malformed");
  const auto scene = random_scene(2, 50);
  output::write_points_bin(dir + "/points.bin", scene);
  output::write_instances(dir, scene);
  output::write_file_atomic(dir + "/points.bin", std::string(25, 'x'));
  test::expect_error([&] { output::read_run_directory(dir); }, "points.bin");
  output::write_points_bin(dir + "/points.bin", scene);
  std::vector<uint32_t> bad = {3, 2};
  output::write_file_atomic(dir + "/instance_points.bin", std::string_view(reinterpret_cast<char*>(bad.data()), 8));
  test::expect_error([&] { output::read_run_directory(dir); }, "instance_points.bin");
  fs::remove_all(dir);
}

TEST(OutputPly, HeaderAndRecordsAreExact) {
  const auto scene = random_scene(3, 101);
  const std::string ply = output::ply_bytes(scene);
  const std::string header_end = "end_header\n";
  const size_t h = ply.find(header_end);
  ASSERT_NE(h, std::string::npos);
  const std::string header = ply.substr(0, h + header_end.size());
  EXPECT_EQ(header.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(header.find("element vertex 101\n"), std::string::npos);
  EXPECT_NE(
      header.find("property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
                  "property uchar blue\nproperty int instance\nend_header\n"),
      std::string::npos);
  ASSERT_EQ(ply.size(), header.size() + 101 * 19);
  const auto owner = output::point_owner(scene);
  size_t none = 0;
  for (size_t p = 0; p < 101; ++p) {
    const char* r = ply.data() + header.size() + 19 * p;
    float xyz[3];
    int32_t id;
    std::memcpy(xyz, r, 12);
    std::memcpy(&id, r + 15, 4);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(xyz[a], scene.points[6 * p + a]);
    // Owner: the first instance (best score) containing the point, else −1.
    int32_t want = -1;
    for (const auto& inst : scene.instances)
      if (std::binary_search(inst.points.begin(), inst.points.end(), uint32_t(p))) {
        want = int32_t(inst.id);
        break;
      }
    EXPECT_EQ(id, want) << "point " << p;
    none += want < 0;
    const auto c = output::display_color(scene, p, owner[p]);
    EXPECT_EQ(std::memcmp(r + 12, c.data(), 3), 0);
    if (want >= 0) EXPECT_EQ(c, output::instance_color(size_t(owner[p])));
  }
  EXPECT_GT(none, 0u);
  // Even points that are multiples of 97 can lie in both instances: the higher-scoring one (listed first) owns them.
  size_t shared = 0;
  for (uint32_t p : scene.instances[1].points)
    if (std::binary_search(scene.instances[0].points.begin(), scene.instances[0].points.end(), p)) {
      EXPECT_EQ(owner[p], 0) << "point " << p;
      ++shared;
    }
  EXPECT_GT(shared, 0u);
}

TEST(OutputRender, TopDownShowsInstancesWhereTheyAre) {
  // Two flat squares at x < 0 and x > 0 on the z = 0 plane, one instance each; the camera looks down.
  output::Scene s;
  for (int i = 0; i < 50; ++i)
    for (int j = 0; j < 50; ++j)
      for (int side = 0; side < 2; ++side)
        s.points.insert(s.points.end(),
                        {(side ? 0.5f : -1.5f) + 0.02f * float(i), 0.02f * float(j), 0.0f, 128, 128, 128});
  output::SceneInstance left, right;
  left.id = 0, left.score = 0.8f, right.id = 1, right.score = 0.7f;
  for (uint32_t p = 0; p < s.num_points(); ++p) (p % 2 ? right : left).points.push_back(p);
  s.instances = {left, right};
  output::RenderOptions o;
  const auto owner = output::point_owner(s);
  const cv::Mat img = output::render_top_down(s, owner, o);
  ASSERT_EQ(img.cols, o.panel_width);
  const auto c0 = output::instance_color(0), c1 = output::instance_color(1);
  auto near = [](cv::Vec3b px, std::array<uint8_t, 3> c) {  // shade ∈ [0.55, 1] of the colour (flat: 0.55)
    for (int a = 0; a < 3; ++a)
      if (std::abs(int(px[a]) - int(std::lround(c[size_t(2 - a)] * 0.55))) > 2) return false;
    return true;
  };
  // Quarter points of the panel: left square on the left, right square on the right.
  const int y = o.panel_height / 2;
  EXPECT_TRUE(near(img.at<cv::Vec3b>(y, o.panel_width / 5), c0)) << img.at<cv::Vec3b>(y, o.panel_width / 5);
  EXPECT_TRUE(near(img.at<cv::Vec3b>(y, 4 * o.panel_width / 5), c1)) << img.at<cv::Vec3b>(y, 4 * o.panel_width / 5);
  // The gap between the squares stays background.
  EXPECT_EQ(img.at<cv::Vec3b>(y, o.panel_width / 2), cv::Vec3b(40, 36, 32));
}

TEST(OutputRender, CameraViewProjectsThroughThePose) {
  // One instance square 2 m in front of an identity camera (looking along +z), centred on the axis.
  output::Scene s;
  for (int i = -10; i <= 10; ++i)
    for (int j = -10; j <= 10; ++j)
      s.points.insert(s.points.end(), {0.02f * float(i), 0.02f * float(j), 2.0f, 10, 20, 30});
  output::SceneInstance inst;
  inst.score = 1;
  for (uint32_t p = 0; p < s.num_points(); ++p) inst.points.push_back(p);
  s.instances = {inst};
  output::Camera cam;
  cam.pose = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  cam.K = {500, 500, 320, 240};
  cam.width = 640, cam.height = 480;
  output::RenderOptions o;
  const cv::Mat img = output::render_from_camera(s, output::point_owner(s), cam, o);
  const auto c = output::instance_color(0);
  EXPECT_EQ(img.at<cv::Vec3b>(240, 320), cv::Vec3b(c[2], c[1], c[0]));
  // The square spans ±0.2 m at 2 m: ±50 px; outside it stays background.
  EXPECT_EQ(img.at<cv::Vec3b>(240, 320 + 49), cv::Vec3b(c[2], c[1], c[0]));
  EXPECT_EQ(img.at<cv::Vec3b>(240, 320 + 60), cv::Vec3b(40, 36, 32));
  // And render_scene writes a PNG that decodes to both panels side by side.
  s.last_camera = cam;
  const auto dir = temp_dir("render");
  output::write_render_png(dir + "/render.png", s, o);
  const cv::Mat png = cv::imread(dir + "/render.png");
  EXPECT_EQ(png.cols, 2 * o.panel_width);
  EXPECT_EQ(png.rows, o.panel_height);
  fs::remove_all(dir);
}

TEST(OutputAtomicFile, ReplacesWholeOrLeavesTheOldFile) {
  const auto dir = temp_dir("atomic");
  output::write_file_atomic(dir + "/a.txt", std::string("first"));
  output::write_file_atomic(dir + "/a.txt", std::string("second, longer"));
  EXPECT_EQ(slurp(dir + "/a.txt"), "second, longer");
  // A target whose folder is missing: error naming it, nothing else touched, no temp file left behind.
  test::expect_error([&] { output::write_file_atomic(dir + "/missing/b.txt", std::string("x")); }, "missing/b.txt");
  // A target that is a folder: the rename fails, the folder and the old files survive.
  fs::create_directories(dir + "/c");
  test::expect_error([&] { output::write_file_atomic(dir + "/c", std::string("x")); }, "/c");
  EXPECT_TRUE(fs::is_directory(dir + "/c"));
  size_t files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1u) << "a temporary file was left behind";
  test::expect_error([&] { output::ensure_directory(dir + "/a.txt"); }, "a.txt");
  fs::remove_all(dir);
}

TEST(OutputAtomicFile, BatchReplacesAllOrNothing) {
  const auto dir = temp_dir("batch");
  output::write_file_atomic(dir + "/a", std::string("old a"));
  output::write_file_atomic(dir + "/b", std::string("old b"));
  {
    output::FileBatch batch;
    batch.stage(dir + "/a", "new a");
    // A failure while producing the rest: the batch is dropped uncommitted.
    test::expect_error([&] { batch.stage(dir + "/missing/b", "new b"); }, "missing/b");
  }
  EXPECT_EQ(slurp(dir + "/a"), "old a");
  EXPECT_EQ(slurp(dir + "/b"), "old b");
  size_t files = 0;
  for (auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u) << "uncommitted temporaries must be removed";
  output::FileBatch batch;
  batch.stage(dir + "/a", "new a");
  batch.stage(dir + "/b", "new b");
  EXPECT_EQ(slurp(dir + "/a"), "old a");  // nothing replaced before commit
  batch.commit();
  EXPECT_EQ(slurp(dir + "/a"), "new a");
  EXPECT_EQ(slurp(dir + "/b"), "new b");
  fs::remove_all(dir);
}

// The last file of a batch marks the set complete: commit() removes its old version before it replaces
// anything, so a commit that stops half-way (here a target that cannot be replaced; for a killed process,
// the kill) leaves no old marker beside new files.
TEST(OutputAtomicFile, BatchCommitRemovesTheOldMarkerFirst) {
  const auto dir = temp_dir("marker");
  output::write_file_atomic(dir + "/a", std::string("old a"));
  output::write_file_atomic(dir + "/index", std::string("old index"));
  fs::create_directories(dir + "/b/held");  // a non-empty folder: renaming a file over it fails
  output::FileBatch batch;
  batch.stage(dir + "/a", "new a");
  batch.stage(dir + "/b", "new b");
  batch.stage(dir + "/index", "new index");
  test::expect_error([&] { batch.commit(); }, "/b");
  EXPECT_FALSE(fs::exists(dir + "/index")) << "the old marker must be gone once any file was replaced";
  EXPECT_EQ(slurp(dir + "/a"), "new a");
  for (auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
  fs::remove_all(dir);
}

// Temporaries of a process that no longer runs are removed; those of a live process are kept.
TEST(OutputAtomicFile, StaleTemporariesOfDeadProcessesAreRemoved) {
  const auto dir = temp_dir("stale");
  const pid_t dead = ::fork();
  if (dead == 0) ::_exit(0);
  int status = 0;
  ::waitpid(dead, &status, 0);
  std::ofstream(dir + "/points.bin.tmp." + std::to_string(dead)) << "left by a killed run";
  std::ofstream(dir + "/points.bin.tmp." + std::to_string(::getppid())) << "a live writer's";
  std::ofstream(dir + "/notes.txt.tmp.1") << "not a target: kept";
  EXPECT_EQ(output::remove_stale_temporaries({dir + "/points.bin", dir + "/instances.json"}), 1u);
  EXPECT_FALSE(fs::exists(dir + "/points.bin.tmp." + std::to_string(dead)));
  EXPECT_TRUE(fs::exists(dir + "/points.bin.tmp." + std::to_string(::getppid())));
  EXPECT_TRUE(fs::exists(dir + "/notes.txt.tmp.1"));
  fs::remove_all(dir);
}
