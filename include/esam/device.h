#pragma once
/// @file
/// The Vulkan devices ESAM-VK can run on, and an opened one. Any Vulkan 1.2 device with compute works:
/// a GPU, or a CPU through Mesa's lavapipe.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "esam/export.h"

namespace esam {

/// One Vulkan device as list_devices() reports it.
struct DeviceInfo {
  uint32_t index = 0;  ///< position in the Vulkan loader's list (what DeviceOptions::device takes)
  std::string name;    ///< e.g. "NVIDIA H100", "llvmpipe (LLVM 15.0.6, 256 bits)"
  std::string type;    ///< discrete, integrated, virtual, cpu, other
  std::string driver;  ///< driver name and version
  uint32_t subgroup_size = 0;
  uint64_t memory_bytes = 0;  ///< device-local heap
  bool selected = false;      ///< the device Device() opens when none is asked for
};

/// Every Vulkan device on this machine. Thread-safe.
/// @throws esam::Error when there is no Vulkan loader or no device
ESAM_API std::vector<DeviceInfo> list_devices();

/// Which device to open and how.
struct DeviceOptions {
  /// Index or case-insensitive name substring; "" = the ESAM_DEVICE environment variable, else the best
  /// device (discrete GPU first).
  std::string device;
  bool validation = false;  ///< Khronos validation layer on; a validation error becomes an esam::Error
  bool quiet = true;        ///< no informational messages on stderr
};

/// An opened device: the Vulkan instance, device and queue every session on it shares. A cheap handle
/// (copies refer to the same device, which lives until the last copy and every session using it are gone).
/// Not thread-safe: a device and the sessions on it are used by one thread at a time (separate Devices,
/// even of the same physical device, may run in parallel threads).
class ESAM_API Device {
 public:
  /// Opens the device.
  /// @throws esam::Error naming the request when no device matches, or when the device lacks a feature
  ///         ESAM-VK needs
  explicit Device(const DeviceOptions& options = {});
  ~Device();
  Device(const Device&);
  Device& operator=(const Device&);

  const DeviceInfo& info() const;

  struct Impl;
  /// Internal: the library's own access to the opened device.
  const std::shared_ptr<Impl>& impl() const { return impl_; }

 private:
  std::shared_ptr<Impl> impl_;
};

}  // namespace esam
