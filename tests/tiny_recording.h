#pragma once
// A tiny posed RGB-D recording in the esam layout, written to a temporary folder for the command-line
// tests: 80×60, a camera 1.2 m above a floor (z = 0) looking down and moving 5 cm in x per frame, a
// 0.3 m box under it.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <opencv2/imgcodecs.hpp>

namespace esam::test {

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path) << text;
}

struct TinyRecording {
  static constexpr int W = 80, H = 60;
  std::filesystem::path dir;
  explicit TinyRecording(const std::string& name, int frames = 3) {
    namespace fs = std::filesystem;
    dir = fs::temp_directory_path() / ("esam_cli_run_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    for (int t = 0; t < frames; ++t) {
      cv::Mat depth(H, W, CV_16UC1), color(H, W, CV_8UC3);
      for (int v = 0; v < H; ++v)
        for (int u = 0; u < W; ++u) {
          const bool box = std::abs(u - W / 2 + 2 * t) < 15 && std::abs(v - H / 2) < 12;
          depth.at<uint16_t>(v, u) = uint16_t(box ? 900 : 1200);
          color.at<cv::Vec3b>(v, u) =
              box ? cv::Vec3b(30, 40, 200) : cv::Vec3b(uint8_t(120 + (u % 7)), 140, uint8_t(100 + (v % 5)));
        }
      fs::create_directories(dir / "depth"), fs::create_directories(dir / "color");
      cv::imwrite((dir / "depth" / (std::to_string(t) + ".png")).string(), depth);
      cv::imwrite((dir / "color" / (std::to_string(t) + ".png")).string(), color);
      // Camera-to-world: camera z (forward) = world −z, camera y (down) = world −y; position (0.05 t, 0, 1.2).
      char pose[256];
      std::snprintf(pose, sizeof pose, "1 0 0 %.3f\n0 -1 0 0\n0 0 -1 1.2\n0 0 0 1\n", 0.05 * t);
      write_text(dir / "pose" / (std::to_string(t) + ".txt"), pose);
    }
    write_text(dir / "intrinsic.txt", "60 0 40\n0 60 30\n0 0 1\n");
  }
  ~TinyRecording() { std::filesystem::remove_all(dir); }
  TinyRecording(const TinyRecording&) = delete;
  TinyRecording& operator=(const TinyRecording&) = delete;
  std::string path() const { return dir.string(); }
  std::string out() const { return (dir / "out").string(); }
  std::string run_args(const std::string& extra = "") const {
    return "run " + path() + " --out " + out() + " --points 800 " + extra;
  }
};

}  // namespace esam::test
