#include "session/run_split.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "io/sequence.h"
#include "session/interrupt.h"
#include "session/run_outputs.h"

namespace esam::session {

Shard parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  auto number = [&](const std::string& part) -> size_t {
    if (part.empty() || part.find_first_not_of("0123456789") != std::string::npos || part.size() > 9)
      fail("--shard", "'" + text + "' is not K/N (two whole numbers, e.g. 0/4)");
    return std::stoul(part);
  };
  if (slash == std::string::npos) fail("--shard", "'" + text + "' is not K/N (two whole numbers, e.g. 0/4)");
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  require(s.count >= 1, "--shard", "'" + text + "': N, the number of shards, must be at least 1");
  require(s.index < s.count, "--shard",
          "'" + text + "': K counts from 0 and must be below N (" + std::to_string(s.count) + " shards: 0/" +
              std::to_string(s.count) + " … " + std::to_string(s.count - 1) + "/" + std::to_string(s.count) + ")");
  return s;
}

std::vector<std::string> choose_scenes(const std::vector<std::string>& available, const SplitOptions& o,
                                       const std::string& root) {
  std::vector<std::string> chosen;
  if (o.scenes == "all") {
    chosen = available;
  } else {
    for (const std::string& name : io::split_scene_names(o.scenes, "--scenes")) {
      require(std::find(available.begin(), available.end(), name) != available.end(), "--scenes",
              "no scene '" + name + "' in " + root + " (it has " + std::to_string(available.size()) +
                  " scenes, first: " + available.front() + ")");
      chosen.push_back(name);
    }
  }
  if (o.shard.empty()) return chosen;
  const Shard shard = parse_shard(o.shard);
  std::vector<std::string> mine;
  for (size_t i = shard.index; i < chosen.size(); i += shard.count) mine.push_back(chosen[i]);
  return mine;
}

// All six files, and not a partial result of an interrupted run.
bool run_is_complete(const std::string& dir) {
  for (const std::string& f : run_output_paths(dir))
    if (!std::filesystem::is_regular_file(f)) return false;
  std::ifstream in(dir + "/summary.json");
  const nlohmann::json summary = nlohmann::json::parse(in, nullptr, false);
  return !summary.is_discarded() && !summary.value("partial", false);
}

int run_split(const RunOptions& o, const SplitOptions& split) {
  require(!o.out_dir.empty(), "esam run", "--out DIR is required");
  InterruptGuard interrupt;  // Ctrl-C: the scene on hand stops after its frame, the rest are not started
  const std::vector<std::string> scenes = choose_scenes(io::list_scenes(o.input), split, o.input);
  std::vector<std::string> failed;
  size_t skipped = 0, ran = 0, frames = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t k = 0; k < scenes.size(); ++k) {
    RunOptions one = o;
    one.scene = scenes[k];
    one.out_dir = o.out_dir + "/" + scenes[k];
    if (!o.dump_dir.empty()) one.dump_dir = o.dump_dir + "/" + scenes[k];
    if (!split.force && run_is_complete(one.out_dir)) {
      std::fprintf(stderr, "esam run: scene %zu of %zu: %s already done (%s; --force runs it again)\n", k + 1,
                   scenes.size(), scenes[k].c_str(), one.out_dir.c_str());
      ++skipped;
      continue;
    }
    std::fprintf(stderr, "esam run: scene %zu of %zu: %s\n", k + 1, scenes.size(), scenes[k].c_str());
    try {
      size_t n = 0;
      const int code = run_recording(one, &n);
      frames += n;
      if (code != 0 && InterruptGuard::requested()) {
        std::fprintf(stderr,
                     "esam run: interrupted in scene %zu of %zu (%s); %zu scenes not started; rerun the same "
                     "command to finish the split\n",
                     k + 1, scenes.size(), scenes[k].c_str(), scenes.size() - k - 1);
        return code;
      }
    } catch (const Error& e) {
      std::fprintf(stderr, "esam: error: scene %s: %s\n", scenes[k].c_str(), e.what());
      failed.push_back(scenes[k]);
    }
    ++ran;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const size_t left = scenes.size() - k - 1;
    std::fprintf(stderr,
                 "esam run: %zu of %zu scenes done (%zu skipped as complete), %zu frames in %.0f s (%.2f frames/s), "
                 "about %.0f s left\n",
                 k + 1, scenes.size(), skipped, frames, s, s > 0 ? double(frames) / s : 0.0,
                 s / double(ran) * double(left));
  }
  if (failed.empty()) return 0;
  std::string names;
  for (const auto& f : failed) names += (names.empty() ? "" : ", ") + f;
  std::fprintf(stderr, "esam run: %zu of %zu scenes failed: %s\n", failed.size(), scenes.size(), names.c_str());
  return 1;
}

}  // namespace esam::session
