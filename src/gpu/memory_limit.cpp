// Context::device_memory_limit: how much device memory the arenas may hold, so that a frame or model too
// large for the device is an error at allocation instead of a driver failure or, on CPU drivers whose
// device memory is host memory, an out-of-memory kill of the process.
#include "esam/gpu/context.h"

namespace esam::gpu {

uint64_t Context::device_memory_limit() const {
  if (options_.device_memory_limit) return options_.device_memory_limit;
  const uint64_t heap = caps_.device_local_heap_bytes;
  return caps_.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU ? heap / 2 : heap / 10 * 9;
}

}  // namespace esam::gpu
