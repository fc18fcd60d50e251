// Context: instance, validation messenger, device and queue, memory types, uploads and downloads.
#include "esam/gpu/context.h"

#include <algorithm>
#include <cstring>
#include <iostream>

#include "esam/error.h"
#include "gpu/instance.h"
#include "gpu/vk_check.h"

namespace esam::gpu {

VkBool32 VKAPI_CALL Context::messenger_cb(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                          VkDebugUtilsMessageTypeFlagsEXT,
                                          const VkDebugUtilsMessengerCallbackDataEXT* data, void* user) {
  auto* self = static_cast<Context*>(user);
  const char* msg = data && data->pMessage ? data->pMessage : "(no message)";
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    self->validation_errors_++;
    std::cerr << "[esam validation error] " << msg << "\n";
  } else if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    self->validation_warnings_++;
    std::cerr << "[esam validation warning] " << msg << "\n";
  }
  return VK_FALSE;
}

Context::Context(const ContextOptions& options) : options_(options) {
  InstanceSetup inst = create_instance(options_.validation);
  instance_ = inst.instance;
  debug_utils_ = inst.debug_utils;
  try {
    if (debug_utils_ && options_.validation) {
      auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
          vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT"));
      VkDebugUtilsMessengerCreateInfoEXT mi{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
      mi.messageSeverity =
          VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
      mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT;
      mi.pfnUserCallback = &Context::messenger_cb;
      mi.pUserData = this;
      ESAM_VK_CHECK_CTX(create(instance_, &mi, nullptr, &messenger_), "creating the validation messenger");
    }
    if (debug_utils_) {
      vkCmdBeginDebugUtilsLabelEXT = reinterpret_cast<PFN_vkCmdBeginDebugUtilsLabelEXT>(
          vkGetInstanceProcAddr(instance_, "vkCmdBeginDebugUtilsLabelEXT"));
      vkCmdEndDebugUtilsLabelEXT = reinterpret_cast<PFN_vkCmdEndDebugUtilsLabelEXT>(
          vkGetInstanceProcAddr(instance_, "vkCmdEndDebugUtilsLabelEXT"));
    }

    uint32_t n = 0;
    ESAM_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &n, nullptr));
    std::vector<VkPhysicalDevice> pds(n);
    ESAM_VK_CHECK(vkEnumeratePhysicalDevices(instance_, &n, pds.data()));
    std::vector<DeviceCaps> all;
    for (uint32_t i = 0; i < n; ++i) all.push_back(query_caps(pds[i], i));
    uint32_t pick = pick_device(all, options_.device);
    physical_ = pds[pick];
    caps_ = all[pick];
    vkGetPhysicalDeviceMemoryProperties(physical_, &memory_props_);

    // Enable the optional features the device has; kernels check caps before relying on them.
    VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceVulkan11Features f11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
    f11.pNext = &f12;
    VkPhysicalDeviceFeatures2 have{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    have.pNext = &f11;
    vkGetPhysicalDeviceFeatures2(physical_, &have);
    VkPhysicalDeviceVulkan12Features e12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceVulkan11Features e11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
    e11.pNext = &e12;
    VkPhysicalDeviceFeatures2 want{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    want.pNext = &e11;
    want.features.shaderInt64 = have.features.shaderInt64;
    want.features.shaderInt16 = have.features.shaderInt16;
    e11.storageBuffer16BitAccess = f11.storageBuffer16BitAccess;
    e12.shaderFloat16 = f12.shaderFloat16;
    e12.shaderInt8 = f12.shaderInt8;
    e12.storageBuffer8BitAccess = f12.storageBuffer8BitAccess;
    e12.scalarBlockLayout = f12.scalarBlockLayout;
    e12.hostQueryReset = f12.hostQueryReset;

    std::vector<const char*> exts;
    push_descriptors_ = caps_.push_descriptors && options_.allow_push_descriptors;
    if (push_descriptors_) exts.push_back(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
    float prio = 1.f;
    VkDeviceQueueCreateInfo qi{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qi.queueFamilyIndex = caps_.compute_queue_family;
    qi.queueCount = 1;
    qi.pQueuePriorities = &prio;
    VkDeviceCreateInfo di{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    di.pNext = &want;
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    di.enabledExtensionCount = uint32_t(exts.size());
    di.ppEnabledExtensionNames = exts.data();
    // A CPU driver's workers are among the threads it creates with the device.
    const bool pin_workers = caps_.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU && options_.pin_cpu_driver_threads;
    const std::vector<int> threads_before = pin_workers ? process_threads() : std::vector<int>{};
    ESAM_VK_CHECK_CTX(vkCreateDevice(physical_, &di, nullptr, &device_), "creating the device for " + caps_.name);
    std::vector<int> driver_created;
    if (pin_workers)
      for (int tid : process_threads())
        if (!std::binary_search(threads_before.begin(), threads_before.end(), tid)) driver_created.push_back(tid);
    vkGetDeviceQueue(device_, caps_.compute_queue_family, 0, &queue_);
    if (push_descriptors_)
      vkCmdPushDescriptorSetKHR =
          reinterpret_cast<PFN_vkCmdPushDescriptorSetKHR>(vkGetDeviceProcAddr(device_, "vkCmdPushDescriptorSetKHR"));
    if (push_descriptors_ && !vkCmdPushDescriptorSetKHR) push_descriptors_ = false;

    VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = caps_.compute_queue_family;
    ESAM_VK_CHECK(vkCreateCommandPool(device_, &pi, nullptr, &one_shot_pool_));
    VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    ESAM_VK_CHECK(vkCreateFence(device_, &fi, nullptr, &one_shot_fence_));

    profiler_.enabled = options_.profile;
    profiler_.trace_path = options_.profile_trace;
    if (profiler_.enabled && !caps_.timestamps && !options_.quiet)
      std::cerr << "esam: ESAM_PROFILE requested but " << caps_.name << " has no compute timestamps\n";
    if (!caps_.device_local_host_visible)
      staging_ = std::make_unique<Arena>(*this, "staging", MemoryKind::staging, 64ull << 20);
    if (pin_workers) driver_threads_ = pin_cpu_driver_workers(*this, driver_created);
  } catch (...) {
    release();
    throw;
  }
}

Context::~Context() { release(); }

void Context::release() {
  if (device_) vkDeviceWaitIdle(device_);
  if (profiler_.enabled && !profiler_.stats().empty()) {
    std::cerr << profiler_.table();
    if (!profiler_.trace_path.empty()) {
      try {
        profiler_.write_trace(profiler_.trace_path);
      } catch (const std::exception& e) {
        std::cerr << "esam: " << e.what() << "\n";
      }
    }
    profiler_.clear();
  }
  staging_.reset();
  for (auto& [key, p] : pipelines_) {
    if (p->pipeline) vkDestroyPipeline(device_, p->pipeline, nullptr);
    if (p->layout) vkDestroyPipelineLayout(device_, p->layout, nullptr);
    if (p->set_layout) vkDestroyDescriptorSetLayout(device_, p->set_layout, nullptr);
  }
  pipelines_.clear();
  if (one_shot_fence_) vkDestroyFence(device_, one_shot_fence_, nullptr);
  if (one_shot_pool_) vkDestroyCommandPool(device_, one_shot_pool_, nullptr);
  one_shot_fence_ = VK_NULL_HANDLE;
  one_shot_pool_ = VK_NULL_HANDLE;
  if (device_) vkDestroyDevice(device_, nullptr);
  device_ = VK_NULL_HANDLE;
  if (messenger_) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy) destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_) vkDestroyInstance(instance_, nullptr);
  instance_ = VK_NULL_HANDLE;
}

uint32_t Context::memory_type(uint32_t type_bits, MemoryKind kind, bool* host_visible, bool* coherent) const {
  // device: prefer DEVICE_LOCAL|HOST_VISIBLE (zero-copy), then DEVICE_LOCAL. staging: HOST_VISIBLE|COHERENT.
  auto find = [&](VkMemoryPropertyFlags need) -> int {
    for (uint32_t i = 0; i < memory_props_.memoryTypeCount; ++i)
      if ((type_bits & (1u << i)) && (memory_props_.memoryTypes[i].propertyFlags & need) == need) return int(i);
    return -1;
  };
  int t = -1;
  if (kind == MemoryKind::device) {
    if (caps_.device_local_host_visible)
      t = find(VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT | VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT);
    if (t < 0) t = find(VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  } else {
    t = find(VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT |
             VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    if (t < 0) t = find(VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
  }
  if (t < 0) t = find(0);
  if (t < 0) fail("Vulkan", "no memory type fits a buffer on " + caps_.name);
  auto f = memory_props_.memoryTypes[t].propertyFlags;
  if (host_visible) *host_visible = f & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT;
  if (coherent) *coherent = f & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  return uint32_t(t);
}

VkCommandBuffer Context::begin_one_shot() {
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = one_shot_pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  VkCommandBuffer cb;
  ESAM_VK_CHECK(vkAllocateCommandBuffers(device_, &ai, &cb));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  ESAM_VK_CHECK(vkBeginCommandBuffer(cb, &bi));
  return cb;
}

void Context::end_one_shot(VkCommandBuffer cb) {
  ESAM_VK_CHECK(vkEndCommandBuffer(cb));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb;
  ESAM_VK_CHECK(vkResetFences(device_, 1, &one_shot_fence_));
  ESAM_VK_CHECK_CTX(vkQueueSubmit(queue_, 1, &si, one_shot_fence_), "submitting a transfer");
  ESAM_VK_CHECK_CTX(vkWaitForFences(device_, 1, &one_shot_fence_, VK_TRUE, UINT64_MAX), "waiting for a transfer");
  vkFreeCommandBuffers(device_, one_shot_pool_, 1, &cb);
}

static void check_copy(const Tensor& t, size_t bytes, const char* what) {
  require(t.view.valid(), what, "tensor " + t.describe() + " has no memory");
  require(bytes <= t.view.size, what,
          std::to_string(bytes) + " bytes do not fit tensor " + t.describe() + " (" + std::to_string(t.view.size) +
              " bytes)");
}

void Context::upload(const Tensor& dst, const void* src, size_t bytes) {
  check_copy(dst, bytes, "upload");
  if (bytes == 0) return;
  if (void* p = dst.view.mapped()) {
    std::memcpy(p, src, bytes);
    if (!dst.view.block->coherent) {
      VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, dst.view.block->memory, 0, VK_WHOLE_SIZE};
      ESAM_VK_CHECK(vkFlushMappedMemoryRanges(device_, 1, &r));
    }
    return;
  }
  staging_->reset();
  BufferView s = staging_->allocate(bytes);
  std::memcpy(s.mapped(), src, bytes);
  one_shot([&](VkCommandBuffer cb) {
    VkBufferCopy c{s.offset, dst.view.offset, bytes};
    vkCmdCopyBuffer(cb, s.buffer(), dst.view.buffer(), 1, &c);
  });
}

void Context::download(const Tensor& src, void* dst, size_t bytes) {
  check_copy(src, bytes, "download");
  if (bytes == 0) return;
  if (const void* p = src.view.mapped()) {
    if (!src.view.block->coherent) {
      VkMappedMemoryRange r{VK_STRUCTURE_TYPE_MAPPED_MEMORY_RANGE, nullptr, src.view.block->memory, 0, VK_WHOLE_SIZE};
      ESAM_VK_CHECK(vkInvalidateMappedMemoryRanges(device_, 1, &r));
    }
    std::memcpy(dst, p, bytes);
    return;
  }
  staging_->reset();
  BufferView s = staging_->allocate(bytes);
  one_shot([&](VkCommandBuffer cb) {
    VkBufferCopy c{src.view.offset, s.offset, bytes};
    vkCmdCopyBuffer(cb, src.view.buffer(), s.buffer(), 1, &c);
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER, nullptr, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_ACCESS_HOST_READ_BIT};
    vkCmdPipelineBarrier(cb, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0,
                         nullptr);
  });
  std::memcpy(dst, s.mapped(), bytes);
}

}  // namespace esam::gpu
