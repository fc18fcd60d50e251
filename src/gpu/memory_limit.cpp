// Context::device_memory_limit: how much device memory the arenas may hold, so that a frame or model too
// large for the device is an error at allocation instead of a driver failure or, on CPU drivers whose
// device memory is host memory, an out-of-memory kill of the process.
#include <unistd.h>

#include "esam/gpu/context.h"

namespace esam::gpu {

uint64_t Context::device_memory_limit() const {
  if (options_.device_memory_limit) return options_.device_memory_limit;
  if (caps_.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    // The heap a CPU driver reports is a nominal figure; what bounds it is the machine's memory, which the
    // rest of the process needs too.
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    if (pages > 0 && page > 0) return uint64_t(pages) * uint64_t(page) / 2;
  }
  return caps_.device_local_heap_bytes / 10 * 9;
}

}  // namespace esam::gpu
