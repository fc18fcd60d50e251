// Context::pipeline: compute pipelines created on first use and cached by (shader, specialization constants).
#include <algorithm>
#include <chrono>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "gpu/shader_registry.h"
#include "gpu/vk_check.h"

namespace esam::gpu {

static const ShaderModuleWords& find_shader(const std::string& name) {
  for (const auto& s : shader_registry())
    if (name == s.name) return s;
  std::string known;
  for (const auto& s : shader_registry()) known += std::string(known.empty() ? "" : ", ") + s.name;
  fail("pipeline", "no embedded shader named '" + name + "' (known: " + known + ")");
}

static VkDescriptorType descriptor_type(ResourceKind k) {
  switch (k) {
    case ResourceKind::storage_buffer:
      return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    case ResourceKind::uniform_texel_buffer:
      return VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
    case ResourceKind::storage_texel_buffer:
      return VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
  }
  return VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
}

Pipeline& Context::pipeline(const std::string& shader, const SpecConstants& spec_in) {
  SpecConstants spec = spec_in;
  std::sort(spec.begin(), spec.end());
  std::string key = shader;
  for (auto& [name, v] : spec) key += "|" + name + "=" + std::to_string(v);
  auto it = pipelines_.find(key);
  if (it != pipelines_.end()) return *it->second;

  const ShaderModuleWords& words = find_shader(shader);
  auto p = std::make_unique<Pipeline>();
  p->shader = shader;
  p->spec = spec;
  p->reflection = reflect_spirv(words.words, words.count, shader, words.spec_names);
  // Names to constant_ids, in id order for the specialization info.
  std::vector<std::pair<uint32_t, uint32_t>> by_id;
  for (size_t i = 0; i < spec.size(); ++i) {
    require(i == 0 || spec[i].first != spec[i - 1].first, "pipeline",
            shader + ": specialization constant " + spec[i].first + " given twice");
    const auto& known = p->reflection.spec_constants;
    auto c = known.find(spec[i].first);
    if (c == known.end()) {
      std::string names;
      for (const auto& [name, id] : known) names += (names.empty() ? "" : ", ") + name;
      fail("pipeline", shader + " has no specialization constant named '" + spec[i].first +
                           "' (known: " + (names.empty() ? "none" : names) + ")");
    }
    by_id.emplace_back(c->second, spec[i].second);
  }
  std::sort(by_id.begin(), by_id.end());
  require(p->reflection.push_bytes <= caps_.max_push_constants, "pipeline",
          shader + " needs " + std::to_string(p->reflection.push_bytes) + " bytes of push constants");

  std::vector<VkDescriptorSetLayoutBinding> bindings;
  for (const auto& r : p->reflection.resources) {
    VkDescriptorSetLayoutBinding b{};
    b.binding = r.binding;
    b.descriptorType = descriptor_type(r.kind);
    b.descriptorCount = 1;
    b.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    bindings.push_back(b);
  }
  VkDescriptorSetLayoutCreateInfo sl{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  if (push_descriptors_) sl.flags = VK_DESCRIPTOR_SET_LAYOUT_CREATE_PUSH_DESCRIPTOR_BIT_KHR;
  sl.bindingCount = uint32_t(bindings.size());
  sl.pBindings = bindings.data();
  ESAM_VK_CHECK_CTX(vkCreateDescriptorSetLayout(device_, &sl, nullptr, &p->set_layout),
                    "creating the layout of " + shader);

  VkPushConstantRange range{VK_SHADER_STAGE_COMPUTE_BIT, 0, (p->reflection.push_bytes + 3u) & ~3u};
  VkPipelineLayoutCreateInfo pl{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pl.setLayoutCount = 1;
  pl.pSetLayouts = &p->set_layout;
  pl.pushConstantRangeCount = range.size ? 1 : 0;
  pl.pPushConstantRanges = &range;
  ESAM_VK_CHECK_CTX(vkCreatePipelineLayout(device_, &pl, nullptr, &p->layout),
                    "creating the pipeline layout of " + shader);

  VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  mi.codeSize = words.count * 4;
  mi.pCode = words.words;
  VkShaderModule module;
  ESAM_VK_CHECK_CTX(vkCreateShaderModule(device_, &mi, nullptr, &module), "creating the shader module " + shader);

  std::vector<VkSpecializationMapEntry> entries;
  std::vector<uint32_t> data;
  for (auto& [id, v] : by_id) {
    entries.push_back({id, uint32_t(data.size() * 4), 4});
    data.push_back(v);
  }
  VkSpecializationInfo si{uint32_t(entries.size()), entries.data(), data.size() * 4, data.data()};
  VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  ci.stage.module = module;
  ci.stage.pName = "main";
  ci.stage.pSpecializationInfo = entries.empty() ? nullptr : &si;
  ci.layout = p->layout;
  VkResult r = vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &ci, nullptr, &p->pipeline);
  vkDestroyShaderModule(device_, module, nullptr);
  ESAM_VK_CHECK_CTX(r, "creating the compute pipeline " + key);
  Pipeline& ref = *p;
  pipelines_.emplace(key, std::move(p));
  pipeline_keys_.push_back(key);
  return ref;
}

}  // namespace esam::gpu
