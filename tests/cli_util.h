#pragma once
// Runs the built `esam` tool (beside the test binary) as a user would, capturing its output.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

namespace esam::test {

inline std::string esam_binary() {
  return (std::filesystem::read_symlink("/proc/self/exe").parent_path() / "esam").string();
}

struct CliResult {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline CliResult run_esam(const std::string& args) {
  CliResult r;
  FILE* p = ::popen((esam_binary() + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = ::pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace esam::test
