#pragma once
#include <vulkan/vulkan.h>

#include "esam/gpu/caps.h"

namespace esam::gpu {

struct InstanceSetup {
  VkInstance instance = VK_NULL_HANDLE;
  bool debug_utils = false;
};

// Vulkan 1.2 instance; with the Khronos validation layer when `validation` (throws if it is not installed).
InstanceSetup create_instance(bool validation);

DeviceCaps query_caps(VkPhysicalDevice pd, uint32_t index);

}  // namespace esam::gpu
