// esam: the ESAM-VK command-line tool. The sub-commands live in cmd_*.cpp and register themselves.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "esam/error.h"

namespace esam::cli {

std::vector<RegisteredCommand>& command_registry() {
  static std::vector<RegisteredCommand> registry;
  return registry;
}

Command::Command(int order, Add add) { command_registry().push_back({order, std::move(add)}); }

}  // namespace esam::cli

int main(int argc, char** argv) {
  CLI::App app{"ESAM-VK: online 3D instance segmentation (EmbodiedSAM) on any Vulkan device"};
  app.require_subcommand(1);

  auto registry = esam::cli::command_registry();
  std::stable_sort(registry.begin(), registry.end(), [](auto& a, auto& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, esam::cli::Command::Run>> commands;
  for (auto& c : registry) {
    size_t before = app.get_subcommands({}).size();
    auto run = c.add(app);
    auto subs = app.get_subcommands({});
    if (subs.size() != before + 1) {
      std::fprintf(stderr, "esam: internal error: a command registration must add exactly one sub-command\n");
      return 2;
    }
    commands.emplace_back(subs.back(), std::move(run));
  }

  CLI11_PARSE(app, argc, argv);
  try {
    for (auto& [sub, run] : commands)
      if (sub->parsed()) return run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "esam: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
