// `esam run` as a user meets it: the built tool on tiny recordings written here (esam layout, 80×60,
// three frames of a floor with a box), each bad input giving a clear message naming the file and a
// non-zero exit code, and a good recording producing every output.
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "model/npy.h"
#include "cli_util.h"
#include "tiny_recording.h"
#include "harness.h"
#include "output/run_files.h"

namespace fs = std::filesystem;

namespace {

using esam::test::esam_binary;
using esam::test::TinyRecording;
constexpr int W = TinyRecording::W, H = TinyRecording::H;
using esam::test::write_text;
using Result = esam::test::CliResult;
using esam::test::run_esam;

void expect_failure(const Result& r, const std::string& names, const std::string& says) {
  EXPECT_NE(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("esam: error: "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(names), std::string::npos) << "message should name " << names << ":\n" << r.output;
  EXPECT_NE(r.output.find(says), std::string::npos) << "message should say " << says << ":\n" << r.output;
}

}  // namespace

TEST(CliRun, GoodRecordingWritesEveryOutput) {
  TinyRecording rec("good");
  const auto r = run_esam(rec.run_args());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("no weights given: running the training-free geometric baseline"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("frame 3/3"), std::string::npos) << "plain progress lines when not on a terminal:\n"
                                                           << r.output;
  EXPECT_NE(r.output.find("stage "), std::string::npos) << "stage table:\n" << r.output;
  for (const char* f :
       {"points.bin", "instance_points.bin", "instances.json", "instances.ply", "summary.json", "render.png"})
    EXPECT_TRUE(fs::is_regular_file(fs::path(rec.out()) / f)) << f;
  const auto scene = esam::output::read_run_directory(rec.out());
  EXPECT_GT(scene.num_points(), 100u);
  EXPECT_FALSE(scene.instances.empty());
  std::ifstream sj(fs::path(rec.out()) / "summary.json");
  const auto summary = nlohmann::json::parse(sj);
  EXPECT_EQ(summary["frames"]["processed"], 3);
  EXPECT_EQ(summary["merge"], "geometric");
  EXPECT_EQ(summary["per_frame"].size(), 3u);
  const cv::Mat png = cv::imread((fs::path(rec.out()) / "render.png").string());
  EXPECT_FALSE(png.empty());
  // Same input and seed → bit-identical outputs.
  const std::string first = rec.out() + "/../first";
  fs::rename(rec.out(), first);
  ASSERT_EQ(run_esam(rec.run_args()).code, 0);
  for (const char* f : {"points.bin", "instance_points.bin", "instances.json", "instances.ply"}) {
    std::ifstream a(fs::path(first) / f, std::ios::binary), b(fs::path(rec.out()) / f, std::ios::binary);
    EXPECT_TRUE(std::equal(std::istreambuf_iterator<char>(a), {}, std::istreambuf_iterator<char>(b))) << f;
  }
}

TEST(CliRun, DumpWritesEachFramesArrays) {
  TinyRecording rec("dump");
  const std::string dump = rec.path() + "/dump";
  const auto r = run_esam(rec.run_args("--dump " + dump));
  ASSERT_EQ(r.code, 0) << r.output;
  for (int t = 0; t < 3; ++t) {
    char name[32];
    std::snprintf(name, sizeof name, "/frame_%04d", t);
    const fs::path d = dump + name;
    std::ifstream mj(d / "meta.json");
    const auto meta = nlohmann::json::parse(mj);
    EXPECT_FALSE(meta["skipped"].get<bool>());
    const auto pts = esam::model::read_npy((d / "input_points.npy").string());
    const auto masks = esam::model::read_npy((d / "inst_masks.npy").string());
    const size_t K = size_t(masks.shape.at(0));
    EXPECT_EQ(pts.shape, (std::vector<int64_t>{800, 6}));
    EXPECT_EQ(esam::model::read_npy((d / "input_superpoints.npy").string()).shape, (std::vector<int64_t>{800}));
    EXPECT_EQ(masks.shape, (std::vector<int64_t>{int64_t(K), 800}));
    EXPECT_EQ(esam::model::read_npy((d / "inst_boxes.npy").string()).shape, (std::vector<int64_t>{int64_t(K), 6}));
    EXPECT_GT(K, 0u);
  }
}

TEST(CliRun, ProcessedLayoutUsesTheStoredSuperpoints) {
  const fs::path dir = fs::temp_directory_path() / ("esam_cli_run_processed_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "points"), fs::create_directories(dir / "super_points");
  for (int t = 0; t < 2; ++t) {
    // Two 0.5 m squares 3 m apart on z = 0, 300 points each, superpoint ids 7 and 3 (not compact).
    std::vector<float> pts;
    std::vector<int64_t> sp;
    for (int i = 0; i < 600; ++i) {
      const bool b = i % 2;
      const float u = float((i * 37 + t * 11) % 300) / 300.f, v = float((i * 91 + t * 5) % 300) / 300.f;
      pts.insert(pts.end(), {(b ? 3.f : 0.f) + 0.5f * u, 0.5f * v, 0.f, 100, 150, 200});
      sp.push_back(b ? 7 : 3);
    }
    std::ofstream(dir / "points" / (std::to_string(t) + ".bin"), std::ios::binary)
        .write(reinterpret_cast<const char*>(pts.data()), std::streamsize(pts.size() * 4));
    std::ofstream(dir / "super_points" / (std::to_string(t) + ".bin"), std::ios::binary)
        .write(reinterpret_cast<const char*>(sp.data()), std::streamsize(sp.size() * 8));
  }
  const auto r = run_esam("run " + dir.string() + " --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto scene = esam::output::read_run_directory((dir / "out").string());
  ASSERT_EQ(scene.instances.size(), 2u) << r.output;  // each square seen twice, merged
  for (const auto& i : scene.instances) {
    EXPECT_EQ(i.first_frame, 0u);
    EXPECT_EQ(i.last_frame, 1u);
  }
  EXPECT_TRUE(fs::is_regular_file(dir / "out" / "render.png"));
  fs::remove_all(dir);
}

TEST(CliRun, MissingFolder) {
  expect_failure(run_esam("run /nonexistent/recording --out /tmp/x"), "/nonexistent/recording", "no such folder");
}

TEST(CliRun, ColourOfAnotherSizeIsResizedToTheDepth) {
  TinyRecording rec("size");
  cv::imwrite((rec.dir / "color" / "1.png").string(), cv::Mat(H / 2, W / 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  const auto r = run_esam(rec.run_args());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("colour 40x30 resized to the depth's 80x60"), std::string::npos) << r.output;
}

TEST(CliRun, ColourOfAnotherAspectRatioIsRefused) {
  TinyRecording rec("aspect");
  cv::imwrite((rec.dir / "color" / "1.png").string(), cv::Mat(H, W / 2, CV_8UC3, cv::Scalar(1, 2, 3)));
  expect_failure(run_esam(rec.run_args()), "color/1.png", "aspect");
}

// A folder of recordings run as a split: one run folder per scene, equal to running each alone.
TEST(CliRun, SplitOfRecordingsGivesOneRunPerScene) {
  TinyRecording a("split_a"), b("split_b", 2);
  const fs::path root = fs::temp_directory_path() / ("esam_cli_run_split_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "in");
  fs::copy(a.dir, root / "in" / "kitchen", fs::copy_options::recursive);
  fs::copy(b.dir, root / "in" / "office", fs::copy_options::recursive);
  const std::string in = (root / "in").string(), out = (root / "out").string();
  const auto r = run_esam("run " + in + " --scenes all --out " + out + " --points 800");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("scene 2 of 2: office"), std::string::npos) << r.output;
  const auto alone =
      run_esam("run " + (root / "in" / "office").string() + " --out " + (root / "alone").string() + " --points 800");
  ASSERT_EQ(alone.code, 0) << alone.output;
  auto read = [](const fs::path& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  EXPECT_TRUE(fs::exists(root / "out" / "kitchen" / "instances.json"));
  EXPECT_EQ(read(root / "out" / "office" / "instances.json"), read(root / "alone" / "instances.json"));
  expect_failure(run_esam("run " + in + " --scenes kitchen,garage --out " + out), "--scenes", "no scene 'garage'");
  expect_failure(run_esam("run " + a.path() + " --scenes all --out " + out), a.path(), "one recording");
  fs::remove_all(root);
}

// Shards of a split: every N-th scene from the K-th, into one OUT; a scene whose run folder is complete is
// skipped, so a shard killed half-way resumes with the scenes it had not finished.
TEST(CliRun, SplitShardsCoverTheSplitAndResume) {
  TinyRecording a("shard_a", 2), b("shard_b", 2), c("shard_c", 2);
  const fs::path root = fs::temp_directory_path() / ("esam_cli_run_shards_" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root / "in");
  for (auto [rec, name] : {std::pair{&a, "s1"}, std::pair{&b, "s2"}, std::pair{&c, "s3"}})
    fs::copy(rec->dir, root / "in" / name, fs::copy_options::recursive);
  const std::string in = (root / "in").string(), out = (root / "out").string();
  const std::string base = "run " + in + " --scenes all --out " + out + " --points 800 ";
  const auto shard0 = run_esam(base + "--shard 0/2"), shard1 = run_esam(base + "--shard 1/2");
  ASSERT_EQ(shard0.code, 0) << shard0.output;
  ASSERT_EQ(shard1.code, 0) << shard1.output;
  EXPECT_NE(shard0.output.find("scene 2 of 2: s3"), std::string::npos) << shard0.output;  // s1, s3
  EXPECT_NE(shard1.output.find("scene 1 of 1: s2"), std::string::npos) << shard1.output;
  for (const char* s : {"s1", "s2", "s3"}) EXPECT_TRUE(fs::exists(root / "out" / s / "instances.json")) << s;
  // A shard killed while writing s3: its index file never appeared. The rerun does s3 only.
  fs::remove(root / "out" / "s3" / "instances.json");
  const auto again = run_esam(base + "--shard 0/2");
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("s1 already done"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("scene 2 of 2: s3\n"), std::string::npos) << again.output;
  EXPECT_TRUE(fs::exists(root / "out" / "s3" / "instances.json"));
  const auto forced = run_esam("run " + in + " --scenes s1 --force --out " + out + " --points 800");
  EXPECT_EQ(forced.code, 0) << forced.output;
  EXPECT_EQ(forced.output.find("already done"), std::string::npos) << forced.output;
  expect_failure(run_esam(base + "--shard 3/2"), "--shard", "must be below N");
  expect_failure(run_esam(base + "--shard 0/0"), "--shard", "at least 1");
  expect_failure(run_esam(base + "--shard 1"), "--shard", "is not K/N");
  expect_failure(run_esam("run " + in + "/s1 --out " + out + " --shard 0/2"), "--shard", "apply to a split");
  fs::remove_all(root);
}

TEST(CliRun, UnreadableImage) {
  TinyRecording rec("unreadable");
  write_text(rec.dir / "depth" / "2.png", "this is not a PNG");
  expect_failure(run_esam(rec.run_args()), "depth/2.png", "cannot read");
}

TEST(CliRun, NanPoseIsSkippedWithAWarning) {
  TinyRecording rec("nanpose");
  write_text(rec.dir / "pose" / "1.txt", "nan 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  const auto r = run_esam(rec.run_args());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("warning: frame 1 skipped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("pose/1.txt"), std::string::npos) << r.output;
  std::ifstream sj(fs::path(rec.out()) / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(sj)["frames"]["skipped"], 1);
}

TEST(CliRun, AllPosesNanIsAnError) {
  TinyRecording rec("allnan");
  for (int t = 0; t < 3; ++t)
    write_text(rec.dir / "pose" / (std::to_string(t) + ".txt"), "nan nan nan nan 0 1 0 0 0 0 1 0 0 0 0 1");
  expect_failure(run_esam(rec.run_args()), rec.path(), "all 3 frames were skipped");
}

TEST(CliRun, EmptyDepth) {
  TinyRecording rec("emptydepth");
  cv::imwrite((rec.dir / "depth" / "0.png").string(), cv::Mat(H, W, CV_16UC1, cv::Scalar(0)));
  expect_failure(run_esam(rec.run_args()), "depth/0.png", "empty depth");
}

TEST(CliRun, MissingIntrinsics) {
  TinyRecording rec("nointrinsics");
  fs::remove(rec.dir / "intrinsic.txt");
  expect_failure(run_esam(rec.run_args()), "intrinsic.txt", "missing intrinsics");
  // ... which --intrinsics supplies.
  EXPECT_EQ(run_esam(rec.run_args("--intrinsics 60,60,40,30")).code, 0);
  expect_failure(run_esam(rec.run_args("--intrinsics 60,60,40")), "--intrinsics", "fx,fy,cx,cy");
}

TEST(CliRun, MasksOfTheWrongSize) {
  TinyRecording rec("masksize");
  const fs::path masks = rec.dir / "my_masks";
  for (int t = 0; t < 3; ++t) {
    fs::create_directories(masks / std::to_string(t));
    cv::Mat m(t == 1 ? H / 2 : H, t == 1 ? W / 2 : W, CV_8UC1, cv::Scalar(0));
    m(cv::Rect(0, 0, m.cols / 2, m.rows / 2)) = 255;
    cv::imwrite((masks / std::to_string(t) / "0.png").string(), m);
  }
  expect_failure(run_esam(rec.run_args("--masks " + masks.string())), "my_masks/1/0.png", "40");
}

TEST(CliRun, UnknownFormat) {
  TinyRecording rec("format");
  expect_failure(run_esam(rec.run_args("--format kinect")), "--format", "unknown format 'kinect'");
}

TEST(CliRun, BadWeightsAndRules) {
  TinyRecording rec("weights");
  expect_failure(run_esam(rec.run_args("--weights model.esamw")), "model.esamw", "weights file not found");
  const std::string junk = rec.path() + "/junk.safetensors";
  {
    std::ofstream f(junk, std::ios::binary);
    f << "not a weights file at all";
  }
  expect_failure(run_esam(rec.run_args("--weights " + junk)), junk, "not a valid safetensors file");
  expect_failure(run_esam(rec.run_args("--merge learned")), "--merge learned", "--weights");
  expect_failure(run_esam(rec.run_args("--merge magic")), "--merge", "unknown rule 'magic'");
  const std::string tiny = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
  expect_failure(run_esam(rec.run_args("--weights " + tiny + " --merge-terms box,colour")), "--merge-terms",
                 "unknown term 'colour'");
  expect_failure(run_esam(rec.run_args("--merge-terms box")), "--merge-terms", "learned rule only");
  expect_failure(run_esam(rec.run_args("--score-support -1")), "--score-support", "finite number >= 0");
  expect_failure(run_esam(rec.run_args("--score-support nan")), "--score-support", "finite number >= 0");
  expect_failure(run_esam(rec.run_args("--merge-threshold -0.5")), "--merge-threshold", "finite number >= 0");
  expect_failure(run_esam(rec.run_args("--mask-vote 2")), "--mask-vote", "fraction in [0, 1]");
}

// The learned path end to end with the tiny fixture network (tests/fixtures/model_tiny): every frame
// through the model, merged by the learned rule on the GPU, all outputs and the network's stage dumps.
TEST(CliRun, LearnedPathWithTinyWeights) {
  TinyRecording rec("learned");
  const std::string weights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
  const std::string dump = rec.path() + "/dump";
  const auto r = run_esam(rec.run_args("--weights " + weights + " --dump " + dump));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("learned (tiny"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("model backbone"), std::string::npos) << r.output;
  for (const char* f :
       {"points.bin", "instance_points.bin", "instances.json", "instances.ply", "summary.json", "render.png"})
    EXPECT_TRUE(fs::exists(rec.out() + "/" + f)) << f;
  for (const char* f : {"point_feats.npy", "mask_logits_3.npy", "inst_merge_feats.npy", "input_points.npy"})
    EXPECT_TRUE(fs::exists(dump + "/frame_0000/" + f)) << f;
  std::ifstream sj(rec.out() + "/summary.json");
  const nlohmann::json summary = nlohmann::json::parse(sj);
  EXPECT_EQ(summary["merge"], "learned");
  // The first frame builds the network's pipelines; the summary counts them and the frame latencies.
  EXPECT_GT(summary["per_frame"][0]["new_pipelines"].get<int>(), 0);
  EXPECT_EQ(summary["latency_ms"]["frames"], 3);
  EXPECT_EQ(summary["latency_ms"]["first"], summary["per_frame"][0]["total_ms"]);
  // The merge ablation is recorded in the summary.
  const auto r2 = run_esam(rec.run_args("--weights " + weights + " --merge-terms feature"));
  ASSERT_EQ(r2.code, 0) << r2.output;
  std::ifstream sj2(rec.out() + "/summary.json");
  EXPECT_EQ(nlohmann::json::parse(sj2)["merge"], "learned (feature term only)");
}

// The warm-up runs the network on synthetic frames before the stream and forgets them: the results are
// bit-identical with and without it.
TEST(CliRun, WarmUpLeavesTheResultsUnchanged) {
  TinyRecording rec("warmup");
  const std::string weights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
  auto read = [](const std::string& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  const auto warm = run_esam(rec.run_args("--weights " + weights));
  ASSERT_EQ(warm.code, 0) << warm.output;
  EXPECT_NE(warm.output.find("network warmed up in"), std::string::npos) << warm.output;
  const std::string with = read(rec.out() + "/instances.json"), with_points = read(rec.out() + "/instance_points.bin");
  {
    // The memory record: host RSS and the device memory the context holds, at frame 0 and the last.
    const auto mem = nlohmann::json::parse(read(rec.out() + "/summary.json"))["memory_per_100_frames"];
    ASSERT_EQ(mem.size(), 2u);
    for (const auto& m : mem) {
      EXPECT_GT(m["host_rss_bytes"].get<uint64_t>(), 1u << 20);
      EXPECT_GT(m["device_bytes"].get<uint64_t>(), 0u);
    }
  }
  EXPECT_GT(nlohmann::json::parse(read(rec.out() + "/summary.json"))["warm_up_ms"].get<double>(), 0.0);
  const auto cold = run_esam(rec.run_args("--weights " + weights + " --no-warm-up"));
  ASSERT_EQ(cold.code, 0) << cold.output;
  EXPECT_EQ(read(rec.out() + "/instances.json"), with);
  EXPECT_EQ(read(rec.out() + "/instance_points.bin"), with_points);
  EXPECT_EQ(nlohmann::json::parse(read(rec.out() + "/summary.json"))["warm_up_ms"].get<double>(), 0.0);
}

// Preparing frame t+1 on a second thread while frame t is on the device changes when the work runs, not
// what it computes: the outputs are bit-identical with --no-overlap, for a CPU mask source (everything
// ahead) and for SAM on the device (only the image decoding ahead).
TEST(CliRun, OverlapLeavesTheResultsUnchanged) {
  TinyRecording rec("overlap", 4);
  const std::string weights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
  const std::string sam = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/sam_tiny/weights.safetensors";
  auto read = [](const std::string& p) {
    std::ifstream f(p);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  for (const std::string& masks :
       {std::string("--masks segmenter"), "--masks sam --sam-weights " + sam + " --sam-policy sam"}) {
    SCOPED_TRACE(masks);
    const auto ahead = run_esam(rec.run_args("--weights " + weights + " " + masks));
    ASSERT_EQ(ahead.code, 0) << ahead.output;
    const std::string instances = read(rec.out() + "/instances.json"),
                      points = read(rec.out() + "/instance_points.bin"), map = read(rec.out() + "/points.bin");
    const auto with = nlohmann::json::parse(read(rec.out() + "/summary.json"));
    EXPECT_TRUE(with["overlap"].get<bool>());
    // Frame 0 is prepared when its turn comes; every later one ran ahead and the push waited for it.
    EXPECT_FALSE(with["per_frame"][0].contains("ahead_ms"));
    for (size_t i = 1; i < 4; ++i) {
      EXPECT_TRUE(with["per_frame"][i].contains("ahead_ms")) << i;
      EXPECT_TRUE(with["per_frame"][i]["stage_ms"].contains("wait for input")) << i;
    }
    const bool sam_masks = masks.find("sam") != std::string::npos;
    EXPECT_EQ(with["per_frame"][1]["ahead_ms"].contains("read images"), sam_masks);
    EXPECT_EQ(with["per_frame"][1]["stage_ms"].contains("2D masks"), sam_masks);  // SAM runs on the pushing thread

    const auto inline_run = run_esam(rec.run_args("--weights " + weights + " " + masks + " --no-overlap"));
    ASSERT_EQ(inline_run.code, 0) << inline_run.output;
    EXPECT_EQ(read(rec.out() + "/instances.json"), instances);
    EXPECT_EQ(read(rec.out() + "/instance_points.bin"), points);
    EXPECT_EQ(read(rec.out() + "/points.bin"), map);
    const auto without = nlohmann::json::parse(read(rec.out() + "/summary.json"));
    EXPECT_FALSE(without["overlap"].get<bool>());
    for (const auto& f : without["per_frame"]) EXPECT_FALSE(f.contains("ahead_ms"));
  }
}

// A bad frame prepared ahead fails at its own push, after the frames before it were merged, with the same
// message as without overlap.
TEST(CliRun, OverlapReportsABadFrameAtItsTurn) {
  TinyRecording rec("overlap_bad", 4);
  write_text(rec.dir / "depth" / "2.png", "garbage");
  const auto ahead = run_esam(rec.run_args("--masks segmenter"));
  const auto inline_run = run_esam(rec.run_args("--masks segmenter --no-overlap"));
  expect_failure(ahead, "2.png", "");
  EXPECT_EQ(ahead.code, inline_run.code);
  auto error_line = [](const std::string& out) { return out.substr(out.find("esam: error: ")); };
  EXPECT_EQ(error_line(ahead.output), error_line(inline_run.output));
  // Frames 0 and 1 were pushed (their progress lines are there) before frame 2 failed.
  EXPECT_NE(ahead.output.find("1: "), std::string::npos) << ahead.output;
}

// After the warm-up, frames whose sizes vary (points per voxel, superpoints, queries, instances) build no
// new pipelines: size-dependent kernel choices are either runtime parameters or fixed per layer shape. The
// first frame may still build a few, the second the merge's similarity kernel (the first with stored instances).
TEST(CliRun, FramesOfVaryingSizeBuildNoPipelinesAfterTheSecond) {
  const fs::path dir = fs::temp_directory_path() / ("esam_cli_run_pipelines_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  ASSERT_EQ(run_esam("synth --out " + (dir / "scene").string() + " --seed 5 --preset small").code, 0);
  const std::string weights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
  const auto r =
      run_esam("run " + (dir / "scene").string() + " --masks " + (dir / "scene" / "masks" / "sam-like").string() +
               " --weights " + weights + " --points 3000 --out " + (dir / "out").string());
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream f(dir / "out" / "summary.json");
  const auto summary = nlohmann::json::parse(f);
  std::set<size_t> superpoints;
  for (const auto& fr : summary["per_frame"]) {
    superpoints.insert(fr["superpoints"].get<size_t>());
    if (fr["index"].get<size_t>() >= 2) EXPECT_EQ(fr["new_pipelines"].get<size_t>(), 0u) << fr.dump();
  }
  EXPECT_GE(superpoints.size(), 4u) << "the frames should differ in size";
  fs::remove_all(dir);
}

TEST(CliRun, OutputsWrittenBeforeAnErrorStayValid) {
  TinyRecording rec("rerun");
  ASSERT_EQ(run_esam(rec.run_args()).code, 0);
  const auto before = esam::output::read_run_directory(rec.out());
  // A second run into the same folder that fails on frame 2 leaves the first run's files whole.
  write_text(rec.dir / "depth" / "2.png", "garbage");
  EXPECT_NE(run_esam(rec.run_args()).code, 0);
  const auto after = esam::output::read_run_directory(rec.out());
  EXPECT_EQ(after.points, before.points);
  EXPECT_EQ(after.instances.size(), before.instances.size());
  for (auto& e : fs::directory_iterator(rec.out()))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}

// The shared real recording (../shared/data, passed by ctest as ESAM_SHARED_DATA): two frames with the
// built-in segmenter and the geometric baseline. Skipped when the data are absent.
TEST(CliRun, LivingroomMicroTwoFrames) {
  const char* data = std::getenv("ESAM_SHARED_DATA");
  const fs::path rec = data ? fs::path(data) / "livingroom1-micro" : fs::path();
  if (!data || !fs::is_directory(rec)) GTEST_SKIP() << "ESAM_SHARED_DATA/livingroom1-micro not available";
  const fs::path out = fs::temp_directory_path() / ("esam_cli_run_livingroom_" + std::to_string(::getpid()));
  const auto r = run_esam("run " + rec.string() + " --out " + out.string() +
                          " --max-frames 2 --masks segmenter --merge geometric");
  ASSERT_EQ(r.code, 0) << r.output;
  const auto scene = esam::output::read_run_directory(out.string());
  EXPECT_GT(scene.num_points(), 5000u);
  EXPECT_GT(scene.instances.size(), 5u);
  for (const char* f : {"instances.ply", "summary.json", "render.png"}) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  fs::remove_all(out);
}

// synth → run (geometric baseline) → eval end to end on a small scene, once per mask preset: the scores
// are valid, the oracle masks score well, and AP falls as the fake-SAM noise grows.
TEST(CliRun, SynthRunEvalAcrossMaskPresets) {
  const fs::path dir = fs::temp_directory_path() / ("esam_cli_synth_eval_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const std::string scene = (dir / "scene").string();
  auto r = run_esam("synth --out " + scene + " --seed 3 --preset small");
  ASSERT_EQ(r.code, 0) << r.output;
  std::map<std::string, double> ap50, ap25;
  for (const char* preset : {"oracle", "sam-like", "fastsam-like"}) {
    const std::string out = (dir / preset).string(), json = out + ".json";
    r = run_esam("run " + scene + " --masks " + scene + "/masks/" + preset + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.output;
    r = run_esam("eval --pred " + out + " --gt " + scene + " --json " + json);
    ASSERT_EQ(r.code, 0) << r.output;
    std::ifstream f(json);
    const auto j = nlohmann::json::parse(f);
    ap50[preset] = j["ap50"].get<double>();
    ap25[preset] = j["ap25"].get<double>();
  }
  EXPECT_GE(ap50["oracle"], 0.6);
  EXPECT_GT(ap50["oracle"], ap50["sam-like"]);
  EXPECT_GT(ap50["oracle"], ap50["fastsam-like"]);
  EXPECT_GE(ap25["sam-like"], ap25["fastsam-like"]);
  fs::remove_all(dir);
}
