#include "output/atomic_file.h"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include <signal.h>
#include <unistd.h>

#include "esam/error.h"

namespace esam::output {

namespace {

// Writes bytes to a temporary file beside `path` (flushed to disk) and returns its name.
std::string write_temporary(const std::string& path, std::string_view bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) fail(path, std::string("cannot create the file: ") + std::strerror(errno));
  const bool ok =
      std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int err = errno;
  std::fclose(f);
  if (!ok) {
    std::remove(tmp.c_str());
    fail(path, std::string("cannot write the file: ") + std::strerror(err));
  }
  return tmp;
}

void replace_with(const std::string& tmp, const std::string& path) {
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    fail(path, std::string("cannot replace the file: ") + std::strerror(e));
  }
}

}  // namespace

void write_file_atomic(const std::string& path, std::string_view bytes) {
  replace_with(write_temporary(path, bytes), path);
}

FileBatch::~FileBatch() {
  for (auto& [tmp, target] : staged_) std::remove(tmp.c_str());
}

void FileBatch::stage(const std::string& path, std::string_view bytes) {
  staged_.emplace_back(write_temporary(path, bytes), path);
}

void FileBatch::commit() {
  auto staged = std::move(staged_);
  staged_.clear();
  if (!staged.empty() && std::remove(staged.back().second.c_str()) != 0 && errno != ENOENT) {
    const int e = errno;
    for (auto& [tmp, target] : staged) std::remove(tmp.c_str());
    fail(staged.back().second, std::string("cannot replace the file: ") + std::strerror(e));
  }
  for (size_t i = 0; i < staged.size(); ++i) {
    try {
      replace_with(staged[i].first, staged[i].second);
    } catch (...) {
      for (size_t j = i + 1; j < staged.size(); ++j) std::remove(staged[j].first.c_str());
      throw;
    }
  }
}

void write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  write_file_atomic(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

size_t remove_stale_temporaries(const std::vector<std::string>& targets) {
  namespace fs = std::filesystem;
  size_t removed = 0;
  for (const auto& target : targets) {
    const fs::path t(target);
    std::error_code ec;
    if (!fs::is_directory(t.parent_path().empty() ? "." : t.parent_path(), ec)) continue;
    const std::string prefix = t.filename().string() + ".tmp.";
    for (const auto& e : fs::directory_iterator(t.parent_path().empty() ? "." : t.parent_path(), ec)) {
      const std::string name = e.path().filename().string();
      if (name.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string pid_text = name.substr(prefix.size());
      if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
      const long pid = std::strtol(pid_text.c_str(), nullptr, 10);
      // Another process still writing it (or one we may not signal) keeps its temporary.
      if (pid == ::getpid() || ::kill(pid_t(pid), 0) == 0 || errno != ESRCH) continue;
      if (fs::remove(e.path(), ec)) ++removed;
    }
  }
  return removed;
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (!std::filesystem::is_directory(dir))
    fail(dir, "cannot create the output folder" + (ec ? ": " + ec.message() : ""));
}

}  // namespace esam::output
