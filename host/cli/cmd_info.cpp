// esam info: every Vulkan device with its caps, and which one ESAM-VK selects.
#include <cstdio>
#include <cstdlib>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "esam/gpu/caps.h"

namespace esam::cli {

int run_info(bool json) {
  auto devices = gpu::enumerate_devices();
  const char* req = std::getenv("ESAM_DEVICE");
  uint32_t sel = gpu::pick_device(devices, req ? req : "");
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (auto& d : devices) out.push_back(nlohmann::json::parse(gpu::caps_to_json(d, d.index == sel)));
    std::printf("%s\n", nlohmann::json{{"devices", out}, {"selected", sel}}.dump(2).c_str());
    return 0;
  }
  for (auto& d : devices) {
    std::printf("%s device %u: %s (%s)\n", d.index == sel ? "*" : " ", d.index, d.name.c_str(), d.type.c_str());
    std::printf("    driver        %s %s, Vulkan %u.%u.%u\n", d.driver_name.c_str(), d.driver_info.c_str(),
                VK_API_VERSION_MAJOR(d.api_version), VK_API_VERSION_MINOR(d.api_version),
                VK_API_VERSION_PATCH(d.api_version));
    std::printf("    subgroup      size %u (min %u, max %u), arithmetic %s, ballot %s, shuffle %s, clustered %s\n",
                d.subgroup_size, d.min_subgroup_size, d.max_subgroup_size, d.subgroup_arithmetic ? "yes" : "no",
                d.subgroup_ballot ? "yes" : "no", d.subgroup_shuffle ? "yes" : "no",
                d.subgroup_clustered ? "yes" : "no");
    std::printf("    shared memory %u B, workgroup ≤ %u invocations, max groups %u×%u×%u\n", d.max_shared_memory,
                d.max_workgroup_invocations, d.max_workgroup_count[0], d.max_workgroup_count[1],
                d.max_workgroup_count[2]);
    std::printf(
        "    buffers       storage range %llu MiB, texel elements %llu M, allocation %llu MiB, heap %llu MiB%s\n",
        (unsigned long long)(d.max_storage_buffer_range >> 20), (unsigned long long)(d.max_texel_buffer_elements >> 20),
        (unsigned long long)(d.max_allocation_size >> 20), (unsigned long long)(d.device_local_heap_bytes >> 20),
        d.device_local_host_visible ? ", host-visible device memory" : "");
    std::printf(
        "    features      fp16 %s, int8 %s, int64 %s, float atomics %s, push descriptors %s, timestamps %s (%.3g "
        "ns)\n",
        d.fp16 ? "yes" : "no", d.int8 ? "yes" : "no", d.int64 ? "yes" : "no", d.float_atomic_add ? "yes" : "no",
        d.push_descriptors ? "yes" : "no", d.timestamps ? "yes" : "no", d.timestamp_period_ns);
  }
  std::printf("selected: device %u (override with ESAM_DEVICE=<index or name>)\n", sel);
  return 0;
}

namespace {
const Command info_command(10, [](CLI::App& app) -> Command::Run {
  auto json = std::make_shared<bool>(false);
  auto* sub = app.add_subcommand("info", "List every Vulkan device with its capabilities and the selected one");
  sub->add_flag("--json", *json, "Print JSON instead of a table");
  return [json] { return run_info(*json); };
});
}  // namespace

}  // namespace esam::cli
