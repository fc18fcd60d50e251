#include "esam/error.h"
#include "gpu/vk_check.h"

namespace esam {

Error::~Error() = default;

void fail(const std::string& where, const std::string& what) { throw Error(where + ": " + what); }

}  // namespace esam

namespace esam::gpu {

const char* vk_result_name(VkResult r) {
  switch (r) {
#define C(x) \
  case x:    \
    return #x;
    C(VK_SUCCESS)
    C(VK_NOT_READY) C(VK_TIMEOUT) C(VK_EVENT_SET) C(VK_EVENT_RESET) C(VK_INCOMPLETE) C(VK_ERROR_OUT_OF_HOST_MEMORY)
        C(VK_ERROR_OUT_OF_DEVICE_MEMORY) C(VK_ERROR_INITIALIZATION_FAILED) C(VK_ERROR_DEVICE_LOST)
            C(VK_ERROR_MEMORY_MAP_FAILED) C(VK_ERROR_LAYER_NOT_PRESENT) C(VK_ERROR_EXTENSION_NOT_PRESENT)
                C(VK_ERROR_FEATURE_NOT_PRESENT) C(VK_ERROR_INCOMPATIBLE_DRIVER) C(VK_ERROR_TOO_MANY_OBJECTS)
                    C(VK_ERROR_FORMAT_NOT_SUPPORTED) C(VK_ERROR_FRAGMENTED_POOL) C(VK_ERROR_UNKNOWN)
                        C(VK_ERROR_OUT_OF_POOL_MEMORY) C(VK_ERROR_INVALID_EXTERNAL_HANDLE) C(VK_ERROR_FRAGMENTATION)
                            C(VK_ERROR_INVALID_OPAQUE_CAPTURE_ADDRESS)
#undef C
                                default : return "VK_ERROR_(unlisted)";
  }
}

void vk_fail(VkResult r, const char* call, const char* file, int line, const std::string& context) {
  std::string msg = std::string("Vulkan call failed: ") + call + " returned " + vk_result_name(r) + " (" +
                    std::to_string(int(r)) + ")";
  if (!context.empty()) msg += " while " + context;
  const char* f = file;
  for (const char* p = file; *p; ++p)
    if (*p == '/') f = p + 1;
  msg += " [" + std::string(f) + ":" + std::to_string(line) + "]";
  if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
    msg += "; the scene or model may be too large for this device";
  if (r == VK_ERROR_DEVICE_LOST) msg += "; the device was lost (driver reset or a hung kernel)";
  throw Error(msg);
}

}  // namespace esam::gpu
