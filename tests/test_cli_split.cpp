// A whole split as a user runs it: three `esam synth` scenes as a folder of recordings and as ESAM's
// processed split (`esam convert`), each run in two shards and in one go, then pooled by `esam eval
// --scenes all`: the shards together give the same AP as the single run.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "harness.h"

namespace fs = std::filesystem;
using esam::test::run_esam;

namespace {

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

void expect_ok(const esam::test::CliResult& r, const std::string& what) {
  ASSERT_EQ(r.code, 0) << what << ":\n" << r.output;
}

}  // namespace

TEST(CliSplit, ShardsPooledEqualASingleRunInBothLayouts) {
  const fs::path root = fs::temp_directory_path() / ("esam_cli_split_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path scenes = root / "scenes", processed = root / "processed";
  for (int seed : {11, 12, 13}) {
    const fs::path scene = scenes / ("room" + std::to_string(seed));
    expect_ok(run_esam("synth --out " + scene.string() + " --seed " + std::to_string(seed) +
                       " --preset small --frames 3 --force"),
              "synth");
    expect_ok(run_esam("convert " + scene.string() + " --to processed --out " + processed.string() + " --masks " +
                       (scene / "masks" / "sam-like").string() + " --points 800"),
              "convert");
  }
  struct Layout {
    fs::path input;
    std::string masks;
  };
  // One --masks applies to every scene of a split, and each synthetic scene keeps its own mask folders, so
  // the recordings run with the built-in segmenter; the processed copy carries superpoints from the
  // sam-like masks. What is compared is shards against a single run of the same layout.
  for (const Layout& layout : {Layout{scenes, "--masks segmenter"}, Layout{processed, ""}}) {
    const std::string name = layout.input.filename().string();
    const std::string base = "run " + layout.input.string() + " --scenes all --points 800 " + layout.masks;
    const fs::path single = root / ("single_" + name), sharded = root / ("sharded_" + name);
    expect_ok(run_esam(base + " --out " + single.string()), "single run");
    expect_ok(run_esam(base + " --out " + sharded.string() + " --shard 0/2"), "shard 0/2");
    expect_ok(run_esam(base + " --out " + sharded.string() + " --shard 1/2"), "shard 1/2");
    auto pooled = [&](const fs::path& runs) {
      const fs::path json = runs.string() + ".json";
      expect_ok(run_esam("eval --pred " + runs.string() + " --gt " + layout.input.string() + " --scenes all --json " +
                         json.string()),
                "eval " + runs.string());
      return read_json(json);
    };
    const nlohmann::json a = pooled(single), b = pooled(sharded);
    EXPECT_EQ(a.at("num_scenes"), 3) << name;
    for (const char* key : {"ap", "ap50", "ap25"}) EXPECT_EQ(a.at(key), b.at(key)) << name << " " << key;
    EXPECT_GT(a.at("ap25").get<double>(), 0.0) << name;
  }
  fs::remove_all(root);
}
