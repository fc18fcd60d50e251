// The public Device: a gpu::Context opened once and shared by the sessions that use it.
#include <algorithm>

#include "api/api_internal.h"
#include "esam/error.h"
#include "esam/gpu/caps.h"

namespace esam {

namespace {

DeviceInfo info_of(const gpu::DeviceCaps& caps, bool selected) {
  DeviceInfo d;
  d.index = caps.index;
  d.name = caps.name;
  d.type = caps.type;
  d.driver = caps.driver_name + (caps.driver_info.empty() ? "" : " " + caps.driver_info);
  d.subgroup_size = caps.subgroup_size;
  d.memory_bytes = caps.device_local_heap_bytes;
  d.selected = selected;
  return d;
}

}  // namespace

std::vector<DeviceInfo> list_devices() {
  const auto devices = gpu::enumerate_devices();
  const char* env = std::getenv("ESAM_DEVICE");
  const uint32_t selected = gpu::pick_device(devices, env ? env : "");
  std::vector<DeviceInfo> out;
  for (const auto& d : devices) out.push_back(info_of(d, d.index == selected));
  return out;
}

Device::Device(const DeviceOptions& options) : impl_(std::make_shared<Impl>()) {
  gpu::ContextOptions co = gpu::ContextOptions::from_env();
  if (!options.device.empty()) co.device = options.device;
  co.validation = co.validation || options.validation;
  co.quiet = options.quiet;
  impl_->ctx = std::make_unique<gpu::Context>(co);
  impl_->info = info_of(impl_->ctx->caps(), true);
}

Device::~Device() = default;
Device::Device(const Device&) = default;
Device& Device::operator=(const Device&) = default;

const DeviceInfo& Device::info() const { return impl_->info; }

void check_validation(Device::Impl& device, const char* where) {
  const uint32_t errors = device.ctx->validation_errors();
  if (errors == device.validation_errors_seen) return;
  const uint32_t fresh = errors - device.validation_errors_seen;
  device.validation_errors_seen = errors;
  fail(where, std::to_string(fresh) + " Vulkan validation error(s) (printed on stderr by the validation layer)");
}

io::Intrinsics to_io(const Intrinsics& K) { return {K.fx, K.fy, K.cx, K.cy}; }
Intrinsics from_io(const io::Intrinsics& K) { return {K.fx, K.fy, K.cx, K.cy}; }

}  // namespace esam
