// The geometric baseline end to end through the OnlineSession on a synthetic static room (test_session_scene.h),
// and the geometric segmenter against a reference written from its definition.
#include <cstdlib>
#include <map>
#include <set>

#include "session/online_session.h"
#include "harness.h"
#include "kernel_expect.h"
#include "merge/voxel_map.h"
#include "session/geometric_segmenter.h"
#include "test_session_scene.h"

using namespace esam;

namespace {

session::OnlineSession geometric_session() {
  session::SessionOptions o;
  o.merge = merge::MergeRule::geometric;
  return session::OnlineSession(nullptr, o, std::make_unique<session::GeometricSegmenter>());
}

}  // namespace

TEST(SessionGeometric, StaticRoomGivesOneInstancePerObject) {
  const test::SyntheticRoom room;
  auto s = geometric_session();
  merge::VoxelMap shadow;
  std::vector<std::map<int32_t, int>> votes;
  const size_t frames = 80;  // one turn: every object seen from several positions
  std::set<int32_t> seen;    // surfaces seen with > 100 points in some frame
  for (size_t t = 0; t < frames; ++t) {
    auto f = room.frame(t);
    auto r = s.push(f);
    EXPECT_FALSE(r.skipped);
    EXPECT_EQ(r.points, 20000u);
    auto idx = shadow.insert(f.input.xyz.data(), f.rgb255.data(), f.input.num_points());
    votes.resize(shadow.size());
    for (size_t i = 0; i < idx.size(); ++i)
      ++votes[idx[i]][int32_t(std::lround(f.rgb255[3 * i]))];  // red identifies the surface
  }
  ASSERT_EQ(shadow.size(), s.map().size());
  std::map<int, int> red_to_surface;
  for (int32_t id = 0; id < room.num_surfaces; ++id) red_to_surface[40 + (id * 37) % 200] = id;
  for (size_t t = 0; t < frames; ++t) {
    const auto f = room.frame(t);
    std::map<int32_t, size_t> n;
    for (size_t i = 0; i < f.input.num_points(); ++i) ++n[red_to_surface.at(int(std::lround(f.rgb255[3 * i])))];
    for (auto [id, c] : n)
      if (c > 100) seen.insert(id);
  }
  // Map voxel → majority surface colour key (the red channel identifies the surface in SyntheticRoom).
  auto majority = [&](uint32_t v) {
    int best = -1, key = -1;
    for (auto [k, n] : votes[v])
      if (n > best) best = n, key = k;
    return key;
  };
  std::map<int, int> surface_of_red;
  for (int32_t id = 0; id < room.num_surfaces; ++id) surface_of_red[40 + (id * 37) % 200] = id;
  ASSERT_EQ(surface_of_red.size(), size_t(room.num_surfaces)) << "surface colours must be distinct";

  const auto inst = s.instances();
  std::map<int32_t, int> instances_per_surface;
  for (const auto& i : inst) {
    std::map<int32_t, size_t> count;
    for (uint32_t v : i.points) ++count[surface_of_red.at(majority(v))];
    auto best = std::max_element(count.begin(), count.end(), [](auto& a, auto& b) { return a.second < b.second; });
    EXPECT_GE(double(best->second), 0.9 * double(i.points.size())) << "instance " << i.id << " mixes surfaces";
    ++instances_per_surface[best->first];
    if (std::getenv("ESAM_TEST_VERBOSE"))
      std::printf(
          "instance %u surface %d frames %u-%u count %u points %zu score %.3f box %.2f %.2f %.2f %.2f %.2f %.2f\n",
          i.id, best->first, i.first_frame, i.last_frame, s.merger().instances()[i.id].count, i.points.size(), i.score,
          i.box[0], i.box[1], i.box[2], i.box[3], i.box[4], i.box[5]);
  }
  // The two identical boxes far apart (surfaces 5 and 6, both in view during the turn) are one instance
  // each. Every box seen has one main instance holding ≥ 80 % of its map voxels; a box first glimpsed at
  // a corner and next seen only from another side (no shared cell) may keep that first fragment as a
  // second instance — online merging never fuses two stored instances (docs/inference.md §7.4).
  ASSERT_TRUE(seen.count(5) && seen.count(6));
  EXPECT_EQ(instances_per_surface[5], 1);
  EXPECT_EQ(instances_per_surface[6], 1);
  std::map<int32_t, size_t> voxels_of_surface, largest_instance_on_surface;
  for (uint32_t v = 0; v < s.map().size(); ++v) ++voxels_of_surface[surface_of_red.at(majority(v))];
  for (const auto& i : inst) {
    std::map<int32_t, size_t> count;
    for (uint32_t v : i.points) ++count[surface_of_red.at(majority(v))];
    for (auto [sid, n] : count) largest_instance_on_surface[sid] = std::max(largest_instance_on_surface[sid], n);
  }
  for (int32_t b = 5; b < room.num_surfaces; ++b) {
    if (!seen.count(b)) continue;
    EXPECT_LE(instances_per_surface[b], 2) << "box surface " << b;
    EXPECT_GE(double(largest_instance_on_surface[b]), 0.8 * double(voxels_of_surface[b])) << "box surface " << b;
  }
  // Floor and walls may be seen in pieces as the camera moves but must not explode into fragments.
  for (int32_t b = 0; b < 5; ++b) EXPECT_LE(instances_per_surface[b], 2) << "surface " << b;
  // Sorted by score, descending.
  for (size_t i = 1; i < inst.size(); ++i) EXPECT_GE(inst[i - 1].score, inst[i].score);
}

TEST(SessionGeometric, SameInputSameOutputBitForBit) {
  const test::SyntheticRoom room;
  auto a = geometric_session(), b = geometric_session();
  for (size_t t = 0; t < 6; ++t) a.push(room.frame(t)), b.push(room.frame(t));
  const auto sa = a.scene(), sb = b.scene();
  test::expect_equal(sa.points, sb.points, "map points");
  ASSERT_EQ(sa.instances.size(), sb.instances.size());
  for (size_t i = 0; i < sa.instances.size(); ++i) {
    EXPECT_EQ(sa.instances[i].points, sb.instances[i].points);
    EXPECT_EQ(sa.instances[i].score, sb.instances[i].score);
    EXPECT_EQ(sa.instances[i].id, sb.instances[i].id);
  }
}

TEST(SessionGeometric, SkippedFramesChangeNothing) {
  const test::SyntheticRoom room;
  auto s = geometric_session();
  s.push(room.frame(0));
  const auto before = s.scene();
  pipeline::PreparedFrame skipped;
  skipped.index = 1;
  skipped.skipped = true;
  skipped.skip_reason = "non-finite pose";
  auto r = s.push(skipped);
  EXPECT_TRUE(r.skipped);
  EXPECT_EQ(r.skip_reason, "non-finite pose");
  EXPECT_EQ(s.frames_merged(), 1u);
  EXPECT_EQ(s.frames_pushed(), 2u);
  const auto after = s.scene();
  EXPECT_EQ(after.points, before.points);
  EXPECT_EQ(after.instances.size(), before.instances.size());
}

TEST(SessionGeometric, InstancesCarryAabbOfTheirMapPointsAndFrames) {
  const test::SyntheticRoom room;
  auto s = geometric_session();
  for (size_t t = 0; t < 3; ++t) s.push(room.frame(t));
  const auto scene = s.scene();
  ASSERT_FALSE(scene.instances.empty());
  for (const auto& i : scene.instances) {
    std::array<float, 6> want = {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
    for (uint32_t p : i.points)
      for (int a = 0; a < 3; ++a)
        want[size_t(a)] = std::min(want[size_t(a)], scene.points[6 * p + a]),
        want[size_t(a) + 3] = std::max(want[size_t(a) + 3], scene.points[6 * p + a]);
    EXPECT_EQ(i.aabb, want);
    EXPECT_LE(i.first_frame, i.last_frame);
    EXPECT_LE(i.last_frame, 2u);
    EXPECT_TRUE(std::is_sorted(i.points.begin(), i.points.end()));
  }
}

// The memory of the map and merger state on a long stream of the same room: it must stop growing once
// the room has been seen (it grows with the scene, not with the frames). ESAM_MEMORY_FRAMES=N streams N
// frames instead; the default keeps the test short.
TEST(SessionGeometric, MemoryPlateausOnALongStream) {
  const char* env = std::getenv("ESAM_MEMORY_FRAMES");
  const size_t frames = env ? size_t(std::atol(env)) : 160;
  const test::SyntheticRoom room;
  auto s = geometric_session();
  size_t after_one_turn = 0;
  for (size_t t = 0; t < frames; ++t) {
    s.push(room.frame(t));
    if (t + 1 == 80) after_one_turn = s.memory_bytes();
  }
  const size_t end = s.memory_bytes();
  std::printf(
      "[ memory ] %zu frames: map %zu voxels, %.2f MiB; merger %zu instances, %.2f MiB; total %.2f MiB "
      "(after 80 frames %.2f MiB)\n",
      frames, s.map().size(), double(s.map().memory_bytes()) / (1 << 20), s.merger().instances().size(),
      double(s.merger().memory_bytes()) / (1 << 20), double(end) / (1 << 20), double(after_one_turn) / (1 << 20));
  ASSERT_GT(after_one_turn, 0u);
  EXPECT_LT(double(end), 1.25 * double(after_one_turn)) << "state memory kept growing with frames";
}

TEST(SessionGeometricSegmenter, MatchesDefinition) {
  test::SplitMix64 rng{11};
  for (int trial = 0; trial < 20; ++trial) {
    const size_t N = 500 + rng.next() % 1500;
    const int32_t M = 1 + int32_t(rng.next() % 12);
    model::FrameInput in;
    in.num_superpoints = M;
    for (size_t i = 0; i < N; ++i) {
      // Skewed ids so that some superpoints have ≤ 100 points and are dropped.
      const int32_t s = int32_t(double(M) * std::pow(rng.unit(), 2.0));
      in.superpoints.push_back(std::min(s, M - 1));
      for (int a = 0; a < 3; ++a) in.xyz.push_back(rng.range(-3, 3));
    }
    in.rgb.assign(3 * N, 0.5f);
    const auto got = session::GeometricSegmenter().segment(in);
    size_t k = 0;
    for (int32_t s = 0; s < M; ++s) {
      std::vector<uint8_t> mask(N, 0);
      std::array<float, 6> box = {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
      size_t n = 0;
      for (size_t i = 0; i < N; ++i)
        if (in.superpoints[i] == s) {
          mask[i] = 1, ++n;
          for (int a = 0; a < 3; ++a)
            box[size_t(a)] = std::min(box[size_t(a)], in.xyz[3 * i + a]),
            box[size_t(a) + 3] = std::max(box[size_t(a) + 3], in.xyz[3 * i + a]);
        }
      if (n <= 100) continue;
      ASSERT_LT(k, got.size());
      EXPECT_EQ(std::vector<uint8_t>(got.masks.begin() + k * N, got.masks.begin() + (k + 1) * N), mask);
      EXPECT_EQ(std::vector<float>(got.boxes.begin() + 6 * k, got.boxes.begin() + 6 * k + 6),
                std::vector<float>(box.begin(), box.end()));
      EXPECT_EQ(got.scores[k], float(double(n) / (double(n) + 1000.0)));
      EXPECT_EQ(got.labels[k], 0);
      ++k;
    }
    EXPECT_EQ(got.size(), k);
    EXPECT_EQ(got.merge_dim, 0);
  }
}

TEST(SessionGeometricSegmenter, BadSuperpointIdIsAnError) {
  model::FrameInput in;
  in.xyz = {0, 0, 0, 1, 1, 1};
  in.rgb = in.xyz;
  in.superpoints = {0, 3};
  in.num_superpoints = 2;
  test::expect_error([&] { session::GeometricSegmenter().segment(in); }, "superpoint id 3");
}

TEST(SessionGeometric, StreamPushOfRgbdImages) {
  // A 64×48 depth image of a plane 1 m away with a nearer square, one 2D mask on the square.
  io::RgbdImages img;
  img.width = 64, img.height = 48;
  img.depth.assign(64 * 48, 1000);
  img.rgb.assign(64 * 48 * 3, 90);
  pipeline::MaskSet masks;
  masks.width = 64, masks.height = 48;
  cv::Mat m(48, 64, CV_8UC1, cv::Scalar(0));
  for (int v = 12; v < 36; ++v)
    for (int u = 16; u < 48; ++u) img.depth[size_t(v) * 64 + size_t(u)] = 700, m.at<uint8_t>(v, u) = 255;
  masks.masks.push_back(m);
  const io::Intrinsics K{50, 50, 32, 24};
  const io::Pose pose = {1, 0, 0, 0.1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  session::SessionOptions o;
  o.frame.num_points = 3000;
  session::OnlineSession s(nullptr, o, std::make_unique<session::GeometricSegmenter>());
  auto r = s.push_rgbd(img, K, pose, 1e-3, io::kNoMaxDepth, masks);
  ASSERT_FALSE(r.skipped) << r.skip_reason;
  EXPECT_EQ(r.points, 3000u);
  EXPECT_EQ(r.masks, 1u);
  EXPECT_GE(r.merge.frame_instances, 2u);  // the square and at least one k-means cluster of the plane
  EXPECT_EQ(r.stages.front().stage, "prepare");
  r = s.push_rgbd(img, K, pose, 1e-3, io::kNoMaxDepth, masks);
  EXPECT_GE(r.merge.matched, 1u);  // (k-means clusters of the plane differ: each frame has its own seed)
  io::Pose bad = pose;
  bad[3] = NAN;
  EXPECT_TRUE(s.push_rgbd(img, K, bad, 1e-3, io::kNoMaxDepth, masks).skipped);
  const auto scene = s.scene();
  ASSERT_TRUE(scene.last_camera.has_value());
  EXPECT_EQ(scene.last_camera->pose, pose);  // the skipped frame's camera is not taken
  ASSERT_TRUE(scene.up.has_value());
  EXPECT_NEAR((*scene.up)[1], -1.0, 1e-12);  // image up (−y of the camera) is world −y for this pose
  // The square (depth 0.7 m) is one instance whose points all lie at z = 0.7.
  size_t squares = 0;
  for (const auto& i : scene.instances)
    if (std::abs(i.aabb[2] - 0.7f) < 0.02f && std::abs(i.aabb[5] - 0.7f) < 0.02f) {
      ++squares;
      EXPECT_EQ(s.merger().instances()[i.id].count, 1u) << "seen twice, merged once";
      EXPECT_EQ(i.first_frame, 0u);
      EXPECT_EQ(i.last_frame, 1u);
    }
  EXPECT_EQ(squares, 1u);
}
