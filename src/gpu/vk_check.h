#pragma once
// Every VkResult is checked: a failure throws esam::Error naming the call, the result and the context.
#include <vulkan/vulkan.h>

#include <string>

namespace esam::gpu {

const char* vk_result_name(VkResult r);
[[noreturn]] void vk_fail(VkResult r, const char* call, const char* file, int line, const std::string& context);

}  // namespace esam::gpu

#define ESAM_VK_CHECK_CTX(call, context)                                                                  \
  do {                                                                                                    \
    VkResult esam_vk_r_ = (call);                                                                         \
    if (esam_vk_r_ != VK_SUCCESS) ::esam::gpu::vk_fail(esam_vk_r_, #call, __FILE__, __LINE__, (context)); \
  } while (0)
#define ESAM_VK_CHECK(call) ESAM_VK_CHECK_CTX(call, std::string())
