// Device enumeration, capability queries and device selection.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <sstream>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "esam/gpu/caps.h"
#include "gpu/instance.h"
#include "gpu/vk_check.h"

namespace esam::gpu {

static bool has_layer(const char* name) {
  uint32_t n = 0;
  ESAM_VK_CHECK(vkEnumerateInstanceLayerProperties(&n, nullptr));
  std::vector<VkLayerProperties> layers(n);
  ESAM_VK_CHECK(vkEnumerateInstanceLayerProperties(&n, layers.data()));
  for (auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

static bool has_instance_extension(const char* name) {
  uint32_t n = 0;
  ESAM_VK_CHECK(vkEnumerateInstanceExtensionProperties(nullptr, &n, nullptr));
  std::vector<VkExtensionProperties> ext(n);
  ESAM_VK_CHECK(vkEnumerateInstanceExtensionProperties(nullptr, &n, ext.data()));
  for (auto& e : ext)
    if (std::strcmp(e.extensionName, name) == 0) return true;
  return false;
}

InstanceSetup create_instance(bool validation) {
  InstanceSetup s;
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "esam-vk";
  app.pEngineName = "esam-vk";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, exts;
  if (validation) {
    if (!has_layer("VK_LAYER_KHRONOS_validation"))
      fail("Vulkan",
           "validation requested (ESAM_VALIDATION=1) but VK_LAYER_KHRONOS_validation is not installed "
           "(Debian: apt-get install vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
  }
  if (has_instance_extension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) {
    exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    s.debug_utils = true;
  }
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = uint32_t(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = uint32_t(exts.size());
  ci.ppEnabledExtensionNames = exts.data();
  VkResult r = vkCreateInstance(&ci, nullptr, &s.instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER || r == VK_ERROR_INITIALIZATION_FAILED)
    fail("Vulkan", std::string("no usable Vulkan driver (vkCreateInstance returned ") + vk_result_name(r) +
                       "); install a Vulkan driver, e.g. Mesa lavapipe: apt-get install mesa-vulkan-drivers");
  ESAM_VK_CHECK_CTX(r, "creating the Vulkan instance");
  return s;
}

static std::string type_name(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "cpu";
    default:
      return "other";
  }
}

DeviceCaps query_caps(VkPhysicalDevice pd, uint32_t index) {
  DeviceCaps c;
  c.index = index;
  uint32_t n = 0;
  ESAM_VK_CHECK(vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr));
  std::vector<VkExtensionProperties> ext(n);
  ESAM_VK_CHECK(vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, ext.data()));
  for (auto& e : ext) c.extensions.emplace_back(e.extensionName);
  auto has = [&](const char* name) {
    return std::find(c.extensions.begin(), c.extensions.end(), name) != c.extensions.end();
  };

  VkPhysicalDeviceDriverProperties driver{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceSubgroupProperties sub{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES};
  VkPhysicalDeviceSubgroupSizeControlPropertiesEXT ssc{
      VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_SIZE_CONTROL_PROPERTIES_EXT};
  sub.pNext = &driver;
  bool have_ssc = has(VK_EXT_SUBGROUP_SIZE_CONTROL_EXTENSION_NAME);
  if (have_ssc) driver.pNext = &ssc;
  VkPhysicalDeviceProperties2 props{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  props.pNext = &sub;
  vkGetPhysicalDeviceProperties2(pd, &props);
  const VkPhysicalDeviceLimits& L = props.properties.limits;

  c.name = props.properties.deviceName;
  c.vk_type = props.properties.deviceType;
  c.type = type_name(c.vk_type);
  c.driver_name = driver.driverName;
  c.driver_info = driver.driverInfo;
  c.api_version = props.properties.apiVersion;
  c.vendor_id = props.properties.vendorID;
  c.device_id = props.properties.deviceID;
  c.subgroup_size = sub.subgroupSize;
  c.min_subgroup_size = c.max_subgroup_size = sub.subgroupSize;
  c.subgroup_size_control = have_ssc;
  if (have_ssc && ssc.minSubgroupSize) {
    c.min_subgroup_size = ssc.minSubgroupSize;
    c.max_subgroup_size = ssc.maxSubgroupSize;
  }
  const bool compute_sub = sub.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT;
  auto op = [&](VkSubgroupFeatureFlagBits b) { return compute_sub && (sub.supportedOperations & b); };
  c.subgroup_basic = op(VK_SUBGROUP_FEATURE_BASIC_BIT);
  c.subgroup_vote = op(VK_SUBGROUP_FEATURE_VOTE_BIT);
  c.subgroup_arithmetic = op(VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
  c.subgroup_ballot = op(VK_SUBGROUP_FEATURE_BALLOT_BIT);
  c.subgroup_shuffle = op(VK_SUBGROUP_FEATURE_SHUFFLE_BIT);
  c.subgroup_shuffle_relative = op(VK_SUBGROUP_FEATURE_SHUFFLE_RELATIVE_BIT);
  c.subgroup_clustered = op(VK_SUBGROUP_FEATURE_CLUSTERED_BIT);
  c.subgroup_quad = op(VK_SUBGROUP_FEATURE_QUAD_BIT);

  c.max_shared_memory = L.maxComputeSharedMemorySize;
  c.max_workgroup_invocations = L.maxComputeWorkGroupInvocations;
  for (int i = 0; i < 3; ++i) {
    c.max_workgroup_size[i] = L.maxComputeWorkGroupSize[i];
    c.max_workgroup_count[i] = L.maxComputeWorkGroupCount[i];
  }
  c.max_storage_buffer_range = L.maxStorageBufferRange;
  c.max_texel_buffer_elements = L.maxTexelBufferElements;
  c.max_push_constants = L.maxPushConstantsSize;
  c.min_storage_offset_alignment = L.minStorageBufferOffsetAlignment;
  c.min_texel_offset_alignment = L.minTexelBufferOffsetAlignment;
  c.timestamp_period_ns = L.timestampPeriod;

  VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
  p2.pNext = &m3;
  vkGetPhysicalDeviceProperties2(pd, &p2);
  c.max_allocation_size = m3.maxMemoryAllocationSize;
  c.max_buffer_size = c.max_allocation_size;  // maintenance4's maxBufferSize is 1.3-only; allocation bounds it here

  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(pd, &mem);
  for (uint32_t h = 0; h < mem.memoryHeapCount; ++h)
    if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      c.device_local_heap_bytes = std::max<uint64_t>(c.device_local_heap_bytes, mem.memoryHeaps[h].size);
  for (uint32_t t = 0; t < mem.memoryTypeCount; ++t) {
    auto f = mem.memoryTypes[t].propertyFlags;
    if ((f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) && (f & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) &&
        mem.memoryHeaps[mem.memoryTypes[t].heapIndex].size >= (256ull << 20))
      c.device_local_host_visible = true;
  }

  VkPhysicalDeviceShaderAtomicFloatFeaturesEXT af{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SHADER_ATOMIC_FLOAT_FEATURES_EXT};
  VkPhysicalDeviceVulkan12Features f12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  VkPhysicalDeviceVulkan11Features f11{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_1_FEATURES};
  f11.pNext = &f12;
  if (has(VK_EXT_SHADER_ATOMIC_FLOAT_EXTENSION_NAME)) f12.pNext = &af;
  VkPhysicalDeviceFeatures2 feats{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  feats.pNext = &f11;
  vkGetPhysicalDeviceFeatures2(pd, &feats);
  c.fp16 = f12.shaderFloat16;
  c.int8 = f12.shaderInt8;
  c.int64 = feats.features.shaderInt64;
  c.fp64 = feats.features.shaderFloat64;
  c.storage_16bit = f11.storageBuffer16BitAccess;
  c.storage_8bit = f12.storageBuffer8BitAccess;
  c.float_atomic_add = af.shaderBufferFloat32AtomicAdd;
  c.push_descriptors = has(VK_KHR_PUSH_DESCRIPTOR_EXTENSION_NAME);
  if (c.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU) {
    c.max_loop_iterations = DeviceCaps::kCpuDriverLoopLimit;
    c.loop_budget = DeviceCaps::kCpuDriverLoopBudget;
    c.one_subgroup_workgroups = true;
  }

  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> qf(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, qf.data());
  // Prefer a compute-only family (async compute on discrete GPUs), else any family with compute.
  int best = -1;
  for (uint32_t i = 0; i < n; ++i) {
    if (!(qf[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) continue;
    bool compute_only = !(qf[i].queueFlags & VK_QUEUE_GRAPHICS_BIT);
    if (best < 0 || (compute_only && (qf[size_t(best)].queueFlags & VK_QUEUE_GRAPHICS_BIT))) best = int(i);
  }
  if (best >= 0) {
    c.compute_queue_family = uint32_t(best);
    c.timestamp_valid_bits = qf[size_t(best)].timestampValidBits;
    c.timestamps = c.timestamp_valid_bits > 0 && c.timestamp_period_ns > 0;
  }
  return c;
}

std::vector<DeviceCaps> enumerate_devices() {
  InstanceSetup s = create_instance(false);
  std::vector<DeviceCaps> out;
  try {
    uint32_t n = 0;
    ESAM_VK_CHECK(vkEnumeratePhysicalDevices(s.instance, &n, nullptr));
    std::vector<VkPhysicalDevice> pds(n);
    ESAM_VK_CHECK(vkEnumeratePhysicalDevices(s.instance, &n, pds.data()));
    for (uint32_t i = 0; i < n; ++i) out.push_back(query_caps(pds[i], i));
  } catch (...) {
    vkDestroyInstance(s.instance, nullptr);
    throw;
  }
  vkDestroyInstance(s.instance, nullptr);
  return out;
}

static int type_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 1;
    default:
      return 0;
  }
}

static std::string lower(std::string s) {
  for (char& ch : s) ch = char(std::tolower(static_cast<unsigned char>(ch)));
  return s;
}

uint32_t pick_device(const std::vector<DeviceCaps>& devices, const std::string& request) {
  if (devices.empty())
    fail("Vulkan",
         "no Vulkan device found (for a CPU device install Mesa lavapipe: apt-get install mesa-vulkan-drivers)");
  std::string list;
  for (auto& d : devices) list += "\n  " + std::to_string(d.index) + ": " + d.name + " (" + d.type + ")";
  if (!request.empty()) {
    bool numeric = std::all_of(request.begin(), request.end(),
                               [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); });
    if (numeric) {
      unsigned long i = std::stoul(request);
      if (i >= devices.size()) fail("ESAM_DEVICE", "device index " + request + " out of range; devices:" + list);
      return uint32_t(i);
    }
    for (auto& d : devices)
      if (lower(d.name).find(lower(request)) != std::string::npos) return d.index;
    fail("ESAM_DEVICE", "no device name contains \"" + request + "\"; devices:" + list);
  }
  uint32_t best = 0;
  for (auto& d : devices)
    if (type_rank(d.vk_type) > type_rank(devices[best].vk_type)) best = d.index;
  return best;
}

std::string caps_to_json(const DeviceCaps& c, bool selected) {
  using nlohmann::json;
  json j = {
      {"index", c.index},
      {"name", c.name},
      {"type", c.type},
      {"selected", selected},
      {"driver", c.driver_name},
      {"driver_info", c.driver_info},
      {"api_version", std::to_string(VK_API_VERSION_MAJOR(c.api_version)) + "." +
                          std::to_string(VK_API_VERSION_MINOR(c.api_version)) + "." +
                          std::to_string(VK_API_VERSION_PATCH(c.api_version))},
      {"vendor_id", c.vendor_id},
      {"device_id", c.device_id},
      {"subgroup",
       {{"size", c.subgroup_size},
        {"min", c.min_subgroup_size},
        {"max", c.max_subgroup_size},
        {"size_control", c.subgroup_size_control},
        {"basic", c.subgroup_basic},
        {"vote", c.subgroup_vote},
        {"arithmetic", c.subgroup_arithmetic},
        {"ballot", c.subgroup_ballot},
        {"shuffle", c.subgroup_shuffle},
        {"shuffle_relative", c.subgroup_shuffle_relative},
        {"clustered", c.subgroup_clustered},
        {"quad", c.subgroup_quad}}},
      {"limits",
       {{"max_shared_memory", c.max_shared_memory},
        {"max_workgroup_invocations", c.max_workgroup_invocations},
        {"max_workgroup_size", c.max_workgroup_size},
        {"max_workgroup_count", c.max_workgroup_count},
        {"max_storage_buffer_range", c.max_storage_buffer_range},
        {"max_texel_buffer_elements", c.max_texel_buffer_elements},
        {"max_push_constants", c.max_push_constants},
        {"min_storage_offset_alignment", c.min_storage_offset_alignment},
        {"min_texel_offset_alignment", c.min_texel_offset_alignment},
        {"max_allocation_size", c.max_allocation_size},
        {"device_local_heap_bytes", c.device_local_heap_bytes},
        {"max_loop_iterations", c.max_loop_iterations},
        {"loop_budget", c.loop_budget}}},
      {"features",
       {{"fp16", c.fp16},
        {"int8", c.int8},
        {"int64", c.int64},
        {"fp64", c.fp64},
        {"storage_16bit", c.storage_16bit},
        {"storage_8bit", c.storage_8bit},
        {"float_atomic_add", c.float_atomic_add},
        {"push_descriptors", c.push_descriptors},
        {"timestamps", c.timestamps},
        {"timestamp_period_ns", c.timestamp_period_ns},
        {"device_local_host_visible", c.device_local_host_visible},
        {"one_subgroup_workgroups", c.one_subgroup_workgroups}}},
  };
  return j.dump();
}

}  // namespace esam::gpu
