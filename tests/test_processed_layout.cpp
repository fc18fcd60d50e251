// ESAM's processed layout (docs/inference.md §2.2): detection, integer frame order, exact reading of the stored
// points / superpoints / GT, the frame preparation on top of it, and a clear error naming the file for
// each kind of bad file.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <map>

#include "io/processed.h"
#include "io/sequence.h"
#include "harness.h"
#include "kernel_expect.h"
#include "pipeline/frame_input.h"
#include "test_pipeline_util.h"

namespace fs = std::filesystem;
using namespace esam;
using esam::test::error_of;

namespace {

struct StoredFrame {
  std::vector<float> rows;  // N×6
  std::vector<int64_t> superpoints, instance, semantic;
};

StoredFrame random_frame(size_t n, uint64_t seed) {
  test::SplitMix rng(seed);
  StoredFrame f;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) f.rows.push_back(float(rng.uniform(-4, 4)));
    for (int c = 0; c < 3; ++c) f.rows.push_back(float(rng.below(256)));
    f.superpoints.push_back(int64_t(3 * rng.below(7) + 5));  // ids with gaps: 5, 8, …, 23
    f.instance.push_back(int64_t(rng.below(4)));
    f.semantic.push_back(int64_t(rng.below(200)));
  }
  return f;
}

void write_frame(const fs::path& root, const std::string& name, const StoredFrame& f, bool gt) {
  test::write_binary(root / "points" / (name + ".bin"), f.rows);
  test::write_binary(root / "super_points" / (name + ".bin"), f.superpoints);
  if (gt) {
    test::write_binary(root / "instance_mask" / (name + ".bin"), f.instance);
    test::write_binary(root / "semantic_mask" / (name + ".bin"), f.semantic);
  }
}

fs::path processed_layout(const std::string& name, const std::vector<int>& ids, bool gt,
                          std::map<int, StoredFrame>* frames = nullptr) {
  fs::path d = test::fresh_dir(name);
  for (const char* sub : {"points", "super_points"}) fs::create_directories(d / sub);
  if (gt)
    for (const char* sub : {"instance_mask", "semantic_mask"}) fs::create_directories(d / sub);
  for (int id : ids) {
    StoredFrame f = random_frame(size_t(31 + id), uint64_t(id) + 1);
    write_frame(d, std::to_string(id), f, gt);
    if (frames) (*frames)[id] = f;
  }
  return d;
}

}  // namespace

TEST(ProcessedLayout, DetectedSortedAndReadExactly) {
  std::map<int, StoredFrame> stored;
  const fs::path d = processed_layout("ok", {0, 2, 10, 9}, true, &stored);
  const io::Sequence seq = io::open_sequence(d.string());
  EXPECT_EQ(seq.format, "processed");
  ASSERT_EQ(seq.frames.size(), 4u);
  const std::vector<int> order{0, 2, 9, 10};  // integer order: 10 after 9
  for (size_t i = 0; i < order.size(); ++i) {
    EXPECT_EQ(seq.frames[i].name, std::to_string(order[i]));
    const StoredFrame& want = stored[order[i]];
    const io::ProcessedFrame got = io::read_processed_frame(seq.frames[i]);
    const size_t n = want.superpoints.size();
    ASSERT_EQ(got.points.size(), n);
    std::vector<float> xyz, rgb;
    for (size_t p = 0; p < n; ++p)
      for (int c = 0; c < 3; ++c) xyz.push_back(want.rows[6 * p + c]), rgb.push_back(want.rows[6 * p + 3 + c]);
    test::expect_equal(got.points.xyz, xyz, "xyz");
    test::expect_equal(got.points.rgb, rgb, "rgb");
    test::expect_equal(got.superpoints, want.superpoints, "superpoints");
    test::expect_equal(got.instance, want.instance, "instance");
    test::expect_equal(got.semantic, want.semantic, "semantic");
  }
  io::SequenceOptions every;
  every.every = 2;
  EXPECT_EQ(io::open_sequence(d.string(), every).frames.size(), 2u);
  EXPECT_NE(error_of([&] { io::load_frame_points(seq, 0); }).find("processed"), std::string::npos);
}

TEST(ProcessedLayout, PreparedFrameCompactsAndNormalises) {
  std::map<int, StoredFrame> stored;
  const fs::path d = processed_layout("prepare", {3}, true, &stored);
  const io::Sequence seq = io::open_sequence(d.string());
  const pipeline::PreparedFrame f = pipeline::prepare_processed_frame(seq, 0);
  const StoredFrame& want = stored[3];
  const size_t n = want.superpoints.size();
  ASSERT_FALSE(f.skipped);
  ASSERT_EQ(f.input.num_points(), n);
  // Reference compaction from the definition: rank among the distinct ids.
  std::map<int64_t, int32_t> rank;
  for (int64_t id : want.superpoints) rank[id] = 0;
  int32_t r = 0;
  for (auto& [id, v] : rank) v = r++;
  std::vector<int32_t> ids;
  for (int64_t id : want.superpoints) ids.push_back(rank[id]);
  test::expect_equal(f.input.superpoints, ids, "compacted superpoints");
  EXPECT_EQ(f.input.num_superpoints, int32_t(rank.size()));
  std::vector<double> norm;
  std::vector<float> raw;
  for (size_t p = 0; p < n; ++p)
    for (int c = 0; c < 3; ++c) {
      const double v = want.rows[6 * p + 3 + c];
      norm.push_back((v - model::kColorMean[size_t(c)]) / model::kColorStd[size_t(c)]);
      raw.push_back(float(v));
    }
  test::expect_close(f.input.rgb, norm, 1e-6, "normalised colour");
  test::expect_equal(f.rgb255, raw, "raw colour");
  test::expect_equal(f.gt_instance, want.instance, "gt instance");
}

TEST(ProcessedLayout, PerSceneFoldersAreExplained) {
  const fs::path d = test::fresh_dir("nested");
  fs::create_directories(d / "points" / "scene0000_00");
  fs::create_directories(d / "super_points" / "scene0000_00");
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find("holds per-scene folders"), std::string::npos);
  fs::remove_all(d / "points" / "scene0000_00");
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find("no frames found (processed layout)"),
            std::string::npos);
}

TEST(ProcessedLayout, GroundTruthIsOptional) {
  const fs::path d = processed_layout("nogt", {0, 1}, false);
  const auto seq = io::open_sequence(d.string());
  const auto f = io::read_processed_frame(seq.frames[1]);
  EXPECT_EQ(f.points.size(), 32u);
  EXPECT_TRUE(f.instance.empty());
  EXPECT_TRUE(f.semantic.empty());
}

TEST(ProcessedLayout, BadFilesNameTheFile) {
  std::map<int, StoredFrame> stored;
  const fs::path d = processed_layout("bad", {0, 1}, true, &stored);
  auto read1 = [&] { return io::read_processed_frame(io::open_sequence(d.string()).frames[1]); };
  auto expect_file_error = [&](const std::string& file, const std::string& text) {
    const std::string e = error_of(read1);
    EXPECT_NE(e.find(file), std::string::npos) << e;
    EXPECT_NE(e.find(text), std::string::npos) << e;
  };
  StoredFrame f = stored[1];
  const fs::path pts = d / "points" / "1.bin", sp = d / "super_points" / "1.bin", inst = d / "instance_mask" / "1.bin";

  std::vector<float> cut(f.rows.begin(), f.rows.end() - 1);  // 4 bytes short of whole points
  test::write_binary(pts, cut);
  expect_file_error(pts.string(), "not a multiple of 24");
  test::write_binary(pts, std::vector<float>{});
  expect_file_error(pts.string(), "no points");
  std::vector<float> nan_rows = f.rows;
  nan_rows[6 * 5 + 1] = std::numeric_limits<float>::quiet_NaN();
  test::write_binary(pts, nan_rows);
  expect_file_error(pts.string(), "non-finite coordinate at point 5");
  std::vector<float> inf_rgb = f.rows;
  inf_rgb[6 * 2 + 4] = std::numeric_limits<float>::infinity();
  test::write_binary(pts, inf_rgb);
  expect_file_error(pts.string(), "non-finite colour at point 2");
  test::write_binary(pts, f.rows);
  EXPECT_EQ(error_of(read1), "");

  std::vector<int64_t> fewer(f.superpoints.begin(), f.superpoints.end() - 1);
  test::write_binary(sp, fewer);
  expect_file_error(sp.string(), "has 31 entries but the points file has 32 points");
  test::write_binary(sp, std::vector<int32_t>(33, 1));  // int32 by mistake: 132 bytes, not whole int64s
  expect_file_error(sp.string(), "not a multiple of 8");
  std::vector<int64_t> negative = f.superpoints;
  negative[7] = -1;
  test::write_binary(sp, negative);
  expect_file_error(sp.string(), "negative superpoint id -1 at point 7");
  test::write_binary(sp, f.superpoints);

  test::write_binary(inst, std::vector<int64_t>(40, 0));
  expect_file_error(inst.string(), "has 40 entries");
  fs::remove(inst);
  const std::string e = error_of([&] { io::open_sequence(d.string()); });
  EXPECT_NE(e.find(inst.string()), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;
  test::write_binary(inst, f.instance);

  fs::remove(sp);
  EXPECT_NE(error_of([&] { io::open_sequence(d.string()); }).find(sp.string()), std::string::npos);
  fs::remove_all(d / "super_points");
  io::SequenceOptions forced;
  forced.format = "processed";
  EXPECT_NE(error_of([&] { io::open_sequence(d.string(), forced); }).find("super_points: missing folder"),
            std::string::npos);
}
