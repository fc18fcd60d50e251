#pragma once
// The Vulkan context: instance, the selected device and its compute queue, caps, the pipeline cache,
// the staging arena, validation and the profiler. Weights live in arenas of their own (esam/model/weights.h).
#include <vulkan/vulkan.h>

#include <atomic>
#include <map>
#include <memory>
#include <string>

#include "esam/gpu/arena.h"
#include "esam/gpu/caps.h"
#include "esam/gpu/cpu_driver_threads.h"
#include "esam/gpu/kernel_tuning.h"
#include "esam/gpu/pipeline.h"
#include "esam/gpu/profiler.h"
#include "esam/gpu/tensor.h"

namespace esam::gpu {

struct ContextOptions {
  std::string device;         // index or name substring; empty = best
  bool validation = false;    // VK_LAYER_KHRONOS_validation + error-counting messenger
  bool profile = false;       // timestamps per dispatch
  std::string profile_trace;  // Chrome-trace JSON path written at destruction
  bool allow_push_descriptors = true;
  bool quiet = false;  // no informational messages on stderr
  // Most device memory the arenas may hold; 0 = from the device: 90 % of its largest device-local heap, or
  // for CPU drivers, whose "device" memory is the host memory the rest of the process uses too, half of
  // the machine's memory.
  uint64_t device_memory_limit = 0;
  // CPU drivers: pin the driver's compute workers to distinct CPUs (esam/gpu/cpu_driver_threads.h). Off by
  // default: a library must not move the threads of the program that embeds it; `esam bench` turns it on.
  bool pin_cpu_driver_threads = false;
  KernelTuning tuning;  // developer overrides of the kernels (docs/tuning.md)

  // `defaults` with every ESAM_* variable that is set applied on top: ESAM_DEVICE, ESAM_VALIDATION,
  // ESAM_PROFILE, ESAM_PROFILE_TRACE, ESAM_NO_PUSH_DESCRIPTORS, ESAM_PIN_CPU_THREADS and the kernel knobs
  // (docs/tuning.md). The only place the library reads its environment.
  static ContextOptions from_env(const ContextOptions& defaults);
  static ContextOptions from_env();  // from_env(ContextOptions{})
};

class Context {
 public:
  explicit Context(const ContextOptions& options = ContextOptions::from_env());
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceCaps& caps() const { return caps_; }
  const ContextOptions& options() const { return options_; }
  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical_device() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  bool uses_push_descriptors() const { return push_descriptors_; }
  bool has_debug_utils() const { return debug_utils_; }
  // What pin_cpu_driver_threads found and did (empty for GPUs and when the option is off).
  const DriverThreadPinning& driver_threads() const { return driver_threads_; }

  // Pipeline for an embedded shader (by file name without .comp), created on first use.
  Pipeline& pipeline(const std::string& shader, const SpecConstants& spec = {});
  size_t pipeline_count() const { return pipelines_.size(); }
  // Each pipeline's key ("shader|NAME=value|…", constants sorted by name), in the order they were created.
  const std::vector<std::string>& pipeline_keys() const { return pipeline_keys_; }

  // Host <-> tensor copies. The caller makes sure no GPU work on the tensor is pending.
  void upload(const Tensor& dst, const void* src, size_t bytes);
  void download(const Tensor& src, void* dst, size_t bytes);

  uint32_t memory_type(uint32_t type_bits, MemoryKind kind, bool* host_visible, bool* coherent) const;
  // Bytes of device memory the context's arenas hold now (every vkAllocateMemory less every vkFreeMemory).
  uint64_t device_bytes_allocated() const { return device_bytes_.load(); }
  // The limit in effect (ContextOptions::device_memory_limit, or the device's default); 0 = none known.
  uint64_t device_memory_limit() const;
  void note_device_memory(int64_t bytes) { device_bytes_ += uint64_t(bytes); }

  Profiler& profiler() { return profiler_; }

  // Validation errors reported by the messenger since creation (0 when validation is off).
  uint32_t validation_errors() const { return validation_errors_.load(); }
  uint32_t validation_warnings() const { return validation_warnings_.load(); }

  // Function pointers of extensions (null when absent).
  PFN_vkCmdPushDescriptorSetKHR vkCmdPushDescriptorSetKHR = nullptr;
  PFN_vkCmdBeginDebugUtilsLabelEXT vkCmdBeginDebugUtilsLabelEXT = nullptr;
  PFN_vkCmdEndDebugUtilsLabelEXT vkCmdEndDebugUtilsLabelEXT = nullptr;

  // Runs `record` into a one-shot command buffer and waits for it (uploads through staging).
  template <class F>
  void one_shot(F&& record);

 private:
  static VKAPI_ATTR VkBool32 VKAPI_CALL messenger_cb(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                     VkDebugUtilsMessageTypeFlagsEXT types,
                                                     const VkDebugUtilsMessengerCallbackDataEXT* data, void* user);
  void release();
  VkCommandBuffer begin_one_shot();
  void end_one_shot(VkCommandBuffer cb);

  ContextOptions options_;
  DeviceCaps caps_;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  VkCommandPool one_shot_pool_ = VK_NULL_HANDLE;
  VkFence one_shot_fence_ = VK_NULL_HANDLE;
  bool push_descriptors_ = false;
  bool debug_utils_ = false;
  VkPhysicalDeviceMemoryProperties memory_props_{};
  std::map<std::string, std::unique_ptr<Pipeline>> pipelines_;
  std::vector<std::string> pipeline_keys_;
  std::unique_ptr<Arena> staging_;
  Profiler profiler_;
  DriverThreadPinning driver_threads_;
  std::atomic<uint32_t> validation_errors_{0}, validation_warnings_{0};
  std::atomic<uint64_t> device_bytes_{0};
};

template <class F>
void Context::one_shot(F&& record) {
  VkCommandBuffer cb = begin_one_shot();
  record(cb);
  end_one_shot(cb);
}

}  // namespace esam::gpu
