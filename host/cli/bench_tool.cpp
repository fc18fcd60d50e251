// Running a baseline tool (the PyTorch references) from a benchmark and reading the JSON it writes.
#include <cstdlib>
#include <fstream>
#include <iterator>

#include "cli/bench_cases.h"

namespace esam::cli {

nlohmann::json run_json_tool(const std::string& command, const std::string& json_path, const std::string& log_path,
                             const std::string& name) {
  const int rc = std::system((command + " > '" + log_path + "' 2>&1").c_str());
  nlohmann::json j;
  if (rc == 0) {
    std::ifstream f(json_path);
    j = nlohmann::json::parse(f, nullptr, false);
  }
  if (rc != 0 || j.is_discarded()) {
    std::ifstream log(log_path);
    const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
    j = {{"error", name + " failed (exit " + std::to_string(rc) + "): " + text.substr(0, 400)}};
  }
  return j;
}

}  // namespace esam::cli
