#pragma once
// What a Vulkan device can do, read once when the context is created (ncnn GpuInfo style).
#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace esam::gpu {

struct DeviceCaps {
  uint32_t index = 0;  // position in vkEnumeratePhysicalDevices
  std::string name;
  std::string type;  // "discrete", "integrated", "virtual", "cpu", "other"
  VkPhysicalDeviceType vk_type = VK_PHYSICAL_DEVICE_TYPE_OTHER;
  std::string driver_name, driver_info;
  uint32_t api_version = 0, vendor_id = 0, device_id = 0;

  // Subgroups.
  uint32_t subgroup_size = 0, min_subgroup_size = 0, max_subgroup_size = 0;
  bool subgroup_size_control = false;
  bool subgroup_basic = false, subgroup_vote = false, subgroup_arithmetic = false, subgroup_ballot = false,
       subgroup_shuffle = false, subgroup_shuffle_relative = false, subgroup_clustered = false, subgroup_quad = false;
  // A workgroup of `invocations` is exactly one subgroup (basic subgroup ops, a fixed subgroup size equal to
  // it), so subgroup barriers synchronise the whole workgroup.
  bool workgroup_is_one_subgroup(uint32_t invocations) const {
    return subgroup_basic && min_subgroup_size == max_subgroup_size && subgroup_size == invocations;
  }

  // Driver policy, set when the device is probed (src/gpu/caps.cpp).
  // CPU drivers (llvmpipe's gallivm) silently end every loop of an invocation once this many loop iterations
  // have run in total (all loops together; leaving a loop counts as one), and the results are then wrong.
  // 0 = unlimited.
  uint64_t max_loop_iterations = 0;
  // What the kernels plan for: max_loop_iterations less a margin (0 = unlimited).
  uint64_t loop_budget = 0;
  // Kernels that can run as one workgroup of one subgroup take that path: CPU drivers run a workgroup that
  // is one subgroup without barrier coroutines, and one dispatch instead of several.
  bool one_subgroup_workgroups = false;
  bool loops_within_budget(uint64_t iterations) const { return !loop_budget || iterations <= loop_budget; }
  bool loops_below_budget(uint64_t iterations) const { return !loop_budget || iterations < loop_budget; }
  // For error messages: "<driver> ends loops after N iterations".
  std::string loop_limit_note() const {
    return driver_name + " ends loops after " + std::to_string(max_loop_iterations) + " iterations";
  }
  // The limit and budget of llvmpipe, which sparse convs also size their register blocks by on GPUs.
  static constexpr uint64_t kCpuDriverLoopLimit = 65535, kCpuDriverLoopBudget = 60000;

  // Limits.
  uint32_t max_shared_memory = 0;
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_size[3] = {0, 0, 0};
  uint32_t max_workgroup_count[3] = {0, 0, 0};
  uint64_t max_storage_buffer_range = 0;
  uint64_t max_texel_buffer_elements = 0;
  uint32_t max_push_constants = 0;
  uint64_t min_storage_offset_alignment = 0;
  uint64_t min_texel_offset_alignment = 0;
  uint64_t max_allocation_size = 0;
  uint64_t max_buffer_size = 0;
  uint64_t device_local_heap_bytes = 0;
  bool device_local_host_visible = false;  // zero-copy uploads (UMA, ReBAR, lavapipe)

  // Features.
  bool fp16 = false, int8 = false, int64 = false, fp64 = false;
  bool storage_16bit = false, storage_8bit = false;
  bool float_atomic_add = false;  // VK_EXT_shader_atomic_float buffer fp32 add
  bool push_descriptors = false;  // VK_KHR_push_descriptor
  bool timestamps = false;
  float timestamp_period_ns = 0.f;
  uint32_t timestamp_valid_bits = 0;
  uint32_t compute_queue_family = 0;

  std::vector<std::string> extensions;  // device extensions
};

// Lists every Vulkan device visible to the loader (creates a temporary instance).
std::vector<DeviceCaps> enumerate_devices();

// Index of the device ESAM-VK picks: ESAM_DEVICE (index or case-insensitive name substring) when set,
// else the best type (discrete > integrated > virtual > cpu), first on ties.
uint32_t pick_device(const std::vector<DeviceCaps>& devices, const std::string& request);

std::string caps_to_json(const DeviceCaps& c, bool selected);

}  // namespace esam::gpu
