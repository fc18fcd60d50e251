#pragma once
// Compute pipelines: created on first use and cached by (shader, specialization constants). The layout
// comes from reflecting the embedded SPIR-V (set 0, one binding per resource, ≤128 B push constants);
// specialization constants are given by the names the shader declares them with.
#include <vulkan/vulkan.h>

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace esam::gpu {

enum class ResourceKind { storage_buffer, uniform_texel_buffer, storage_texel_buffer };
enum class SampledType { none, f32, i32, u32 };

struct ResourceInfo {
  uint32_t binding = 0;
  ResourceKind kind = ResourceKind::storage_buffer;
  SampledType sampled = SampledType::none;  // component type of texel buffers
  bool readonly = false;                    // NonWritable storage buffer
  std::string name;
};

struct ShaderReflection {
  std::vector<ResourceInfo> resources;  // sorted by binding, bindings 0..n-1 of set 0
  uint32_t push_bytes = 0;
  std::vector<uint32_t> spec_ids;                  // sorted constant_ids
  std::map<std::string, uint32_t> spec_constants;  // name -> constant_id; local_size_x_id etc. as local_size_x
};

// Parses the parts of a SPIR-V module that the runtime needs; throws esam::Error on what it cannot bind.
// Spec constant names come from OpName where the module keeps them, and from `spec_names`
// ("NAME=constant_id;...", the embedded shaders' table) otherwise.
ShaderReflection reflect_spirv(const uint32_t* words, size_t count, const std::string& shader,
                               const char* spec_names = nullptr);

// Specialization constant values by name (32-bit: uint, int, bool or float bits), e.g.
// {{"local_size_x", 64}, {"VEC4", 1}}; the workgroup size of `layout(local_size_x_id = N)` is local_size_x.
using SpecConstants = std::vector<std::pair<std::string, uint32_t>>;

struct Pipeline {
  std::string shader;
  SpecConstants spec;  // sorted by name
  ShaderReflection reflection;
  VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
  VkPipelineLayout layout = VK_NULL_HANDLE;
  VkPipeline pipeline = VK_NULL_HANDLE;
};

}  // namespace esam::gpu
