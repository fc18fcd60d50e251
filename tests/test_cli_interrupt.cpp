// `esam run` stopped part-way, as a user or a scheduler stops it: Ctrl-C (SIGINT) finishes the frame on
// hand and writes a partial result marked as such, with a non-zero exit code; SIGKILL at any moment
// leaves the run folder with either the previous complete result or no result (no instances.json),
// never a truncated file or one run's files beside another's.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <random>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "eval/run_loader.h"
#include "harness.h"
#include "output/run_files.h"
#include "session/run_split.h"
#include "tiny_recording.h"

namespace fs = std::filesystem;
using esam::test::TinyRecording;

namespace {

const std::string kTinyWeights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";
const std::vector<std::string> kRunFiles = {"points.bin", "instance_points.bin", "instances.ply",
                                            "render.png", "summary.json",        "instances.json"};

// Starts the built tool with `args` (split on spaces), stdout and stderr into `log`; returns its pid.
pid_t spawn_esam(const std::string& args, const fs::path& log) {
  std::vector<std::string> words = {esam::test::esam_binary()};
  std::istringstream ss(args);
  for (std::string w; ss >> w;) words.push_back(w);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 1), ::dup2(fd, 2), ::close(fd);
    std::vector<char*> argv;
    for (auto& w : words) argv.push_back(w.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  return pid;
}

// The exit code, or 128 + the signal that ended it (as a shell reports it).
int wait_for(pid_t pid) {
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Waits (up to a minute) until the log holds `text`; false if the process ended first or time ran out.
bool wait_for_log(pid_t pid, const fs::path& log, const std::string& text) {
  for (int i = 0; i < 6000; ++i) {
    if (read_file(log).find(text) != std::string::npos) return true;
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return false;
}

std::map<std::string, std::string> run_folder(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& f : kRunFiles)
    if (fs::exists(dir / f)) files[f] = read_file(dir / f);
  return files;
}

}  // namespace

TEST(CliInterrupt, SigintFinishesTheFrameAndWritesAPartialResult) {
  TinyRecording rec("sigint", 40);
  const fs::path log = rec.dir / "log.txt";
  const pid_t pid = spawn_esam(rec.run_args("--weights " + kTinyWeights + " --masks segmenter"), log);
  ASSERT_TRUE(wait_for_log(pid, log, "frame 3/40")) << read_file(log);
  ::kill(pid, SIGINT);
  EXPECT_EQ(wait_for(pid), 128 + SIGINT) << read_file(log);
  const std::string out = read_file(log);
  EXPECT_NE(out.find("esam run: interrupted: stopped after frame"), std::string::npos) << out;
  const auto summary = nlohmann::json::parse(read_file(fs::path(rec.out()) / "summary.json"));
  EXPECT_TRUE(summary["partial"].get<bool>());
  const size_t processed = summary["frames"]["processed"].get<size_t>();
  EXPECT_GE(processed, 3u);
  EXPECT_LT(processed, 40u);
  EXPECT_EQ(summary["per_frame"].size(), processed);
  // The partial result is a valid run folder, and a split's resume does not take it for a finished scene.
  const auto run = esam::output::read_run_directory(rec.out());
  EXPECT_GT(run.points.size(), 0u);
  EXPECT_FALSE(esam::session::run_is_complete(rec.out()));
  EXPECT_TRUE(esam::eval::load_run(rec.out()).partial);  // esam eval scores it, with a warning
  // Finished, the same folder counts as complete.
  ASSERT_EQ(esam::test::run_esam(rec.run_args("--merge geometric --max-frames 2")).code, 0);
  EXPECT_TRUE(esam::session::run_is_complete(rec.out()));
}

TEST(CliInterrupt, SigkillLeavesThePreviousResultOrNone) {
  TinyRecording rec("sigkill", 20);
  const fs::path out = rec.out(), scratch = rec.dir / "scratch";
  const std::string args = "--merge geometric --masks segmenter";
  // The previous result (seed 0) and what the killed run (seed 1) writes when it is let finish.
  ASSERT_EQ(esam::test::run_esam(rec.run_args(args)).code, 0);
  const auto previous = run_folder(out);
  ASSERT_EQ(previous.size(), kRunFiles.size());
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(
      esam::test::run_esam("run " + rec.path() + " --out " + scratch.string() + " --points 800 --seed 1 " + args).code,
      0);
  const double full_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const auto next = run_folder(scratch);
  ASSERT_NE(next.at("instances.json"), previous.at("instances.json"));

  std::mt19937 rng(7);
  std::vector<double> fractions = {0.05, 0.5, 0.9, 0.97, 1.0, 1.03};
  for (int i = 0; i < 6; ++i) fractions.push_back(std::uniform_real_distribution<double>(0.0, 1.1)(rng));
  int previous_kept = 0, none = 0, finished = 0;
  for (double f : fractions) {
    SCOPED_TRACE("killed at " + std::to_string(f) + " of the run's time");
    for (const auto& [name, bytes] : previous) std::ofstream(out / name, std::ios::binary) << bytes;
    const pid_t pid = spawn_esam(rec.run_args("--seed 1 " + args), rec.dir / "log.txt");
    std::this_thread::sleep_for(std::chrono::microseconds(int64_t(f * full_ms * 1000)));
    ::kill(pid, SIGKILL);
    wait_for(pid);
    const auto now = run_folder(out);
    // Every file under its final name is whole: the previous run's or the new run's bytes (summary.json
    // holds timings, so it is checked for being whole JSON of the same run instead).
    for (const auto& [name, bytes] : now) {
      if (name == "summary.json") {
        EXPECT_FALSE(nlohmann::json::parse(bytes, nullptr, false).is_discarded()) << "truncated summary.json";
      } else {
        EXPECT_TRUE(bytes == previous.at(name) || bytes == next.at(name)) << name << " is neither run's";
      }
    }
    if (!now.count("instances.json")) {
      ++none;
      continue;
    }
    // With the index present, the folder is one complete run: all of the previous one, or all of the new one.
    ASSERT_EQ(now.size(), kRunFiles.size());
    const bool is_previous = now.at("instances.json") == previous.at("instances.json");
    for (const auto& [name, bytes] : now)
      if (name != "summary.json")
        EXPECT_EQ(bytes, (is_previous ? previous : next).at(name)) << name << " is from the other run";
    EXPECT_EQ(nlohmann::json::parse(now.at("summary.json"))["seed"].get<int>(), is_previous ? 0 : 1);
    (is_previous ? previous_kept : finished)++;
  }
  std::printf("[ sigkill ] %zu kills: %d kept the previous result, %d left none, %d came after the run finished\n",
              fractions.size(), previous_kept, none, finished);
  EXPECT_GT(previous_kept, 0);  // the early kills, at least, hit the run before its outputs
  // The temporaries the killed runs left are removed by the next run into the folder.
  ASSERT_EQ(esam::test::run_esam(rec.run_args(args)).code, 0);
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().string().find(".tmp."), std::string::npos) << e.path();
}
