#pragma once
// Shared pieces of the libFuzzer targets: a scratch folder per process, writing the input (or parts of it)
// to files there, and the rule every target checks: bad bytes give esam::Error, never a crash, a hang, a
// sanitizer report or another exception.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace esam::fuzz {

inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const auto d = std::filesystem::temp_directory_path() / ("esam_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline void write_file(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), std::streamsize(size));
}
inline void write_file(const std::filesystem::path& path, const std::string& bytes) {
  write_file(path, reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

// The input cut at every "\n--\n" into `n` parts (missing parts are empty), so that one input can fill
// several files of a layout and the seed corpora stay readable text.
inline std::vector<std::string> split_parts(const uint8_t* data, size_t size, size_t n) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts;
  size_t start = 0;
  while (parts.size() + 1 < n) {
    const size_t at = all.find("\n--\n", start);
    if (at == std::string::npos) break;
    parts.push_back(all.substr(start, at - start));
    start = at + 4;
  }
  parts.push_back(all.substr(std::min(start, all.size())));
  parts.resize(n);
  return parts;
}

}  // namespace esam::fuzz
