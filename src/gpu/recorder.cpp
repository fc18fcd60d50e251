// Recorder: dispatch recording with derived barriers, descriptors (push or pooled), timestamps and labels.
#include "esam/gpu/recorder.h"

#include <algorithm>
#include <iostream>

#include "esam/error.h"
#include "esam/gpu/context.h"
#include "gpu/vk_check.h"

namespace esam::gpu {

static constexpr uint32_t kQueryCapacity = 4096;  // two timestamps per dispatch
static constexpr uint32_t kSetsPerPool = 256;

Recorder::Recorder(Context& ctx, VkDeviceSize scratch_block_bytes)
    : ctx_(ctx), scratch_(ctx, "scratch", MemoryKind::device, scratch_block_bytes) {
  VkCommandPoolCreateInfo pi{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pi.queueFamilyIndex = ctx.caps().compute_queue_family;
  ESAM_VK_CHECK(vkCreateCommandPool(ctx.device(), &pi, nullptr, &pool_));
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  ESAM_VK_CHECK(vkAllocateCommandBuffers(ctx.device(), &ai, &cb_));
  VkFenceCreateInfo fi{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  ESAM_VK_CHECK(vkCreateFence(ctx.device(), &fi, nullptr, &fence_));
  timing_ = ctx.profiler().enabled;
}

Recorder::~Recorder() {
  VkDevice d = ctx_.device();
  if (submitted_) vkWaitForFences(d, 1, &fence_, VK_TRUE, UINT64_MAX);
  if (recording_) vkEndCommandBuffer(cb_);
  if (queries_) vkDestroyQueryPool(d, queries_, nullptr);
  if (descriptor_pool_) vkDestroyDescriptorPool(d, descriptor_pool_, nullptr);
  for (VkDescriptorPool p : full_pools_) vkDestroyDescriptorPool(d, p, nullptr);
  vkDestroyFence(d, fence_, nullptr);
  vkDestroyCommandPool(d, pool_, nullptr);
}

void Recorder::begin_if_needed() {
  if (submitted_) wait();
  if (recording_) return;
  VkDevice d = ctx_.device();
  scratch_.reset();
  for (VkDescriptorPool p : full_pools_) vkDestroyDescriptorPool(d, p, nullptr);
  full_pools_.clear();
  if (descriptor_pool_) {
    ESAM_VK_CHECK(vkResetDescriptorPool(d, descriptor_pool_, 0));
    descriptor_sets_left_ = kSetsPerPool;
  }
  ESAM_VK_CHECK(vkResetCommandBuffer(cb_, 0));
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  ESAM_VK_CHECK(vkBeginCommandBuffer(cb_, &bi));
  recording_ = true;
  stats_ = {};
  pending_reads_.clear();
  pending_writes_.clear();
  query_labels_.clear();
  queries_used_ = 0;
  if (timing_ && ctx_.caps().timestamps) {
    if (!queries_) {
      VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
      qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
      qi.queryCount = kQueryCapacity;
      ESAM_VK_CHECK(vkCreateQueryPool(d, &qi, nullptr, &queries_));
      query_capacity_ = kQueryCapacity;
    }
    vkCmdResetQueryPool(cb_, queries_, 0, query_capacity_);
  }
}

static bool overlaps(VkBuffer b, VkDeviceSize lo, VkDeviceSize hi, const std::vector<Recorder::Range>& v);

void Recorder::track(std::initializer_list<Arg> args) {
  // Decide on one barrier for the whole command first, then record its ranges: a barrier emitted in the
  // middle would forget the ranges of the command's own earlier arguments.
  auto range = [](const Tensor& t) {
    return Range{t.view.buffer(), t.view.offset, t.view.offset + std::max<VkDeviceSize>(t.view.size, 1)};
  };
  bool hazard = false;
  for (const Arg& a : args) {
    const Range r = range(*a.tensor);
    const bool reads = a.access != Access::write, writes = a.access != Access::read;
    hazard = hazard || (reads && overlaps(r.buffer, r.begin, r.end, pending_writes_)) ||
             (writes && (overlaps(r.buffer, r.begin, r.end, pending_writes_) ||
                         overlaps(r.buffer, r.begin, r.end, pending_reads_)));
  }
  if (hazard) barrier();
  for (const Arg& a : args) {
    if (a.access != Access::write) pending_reads_.push_back(range(*a.tensor));
    if (a.access != Access::read) pending_writes_.push_back(range(*a.tensor));
  }
}

static bool overlaps(VkBuffer b, VkDeviceSize lo, VkDeviceSize hi, const std::vector<Recorder::Range>& v) {
  for (const auto& r : v)
    if (r.buffer == b && lo < r.end && r.begin < hi) return true;
  return false;
}

void Recorder::barrier() {
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                     VK_ACCESS_TRANSFER_WRITE_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
  const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
  vkCmdPipelineBarrier(cb_, stages, stages | VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  pending_reads_.clear();
  pending_writes_.clear();
  stats_.barriers++;
}

static VkFormat texel_format(SampledType st, DType dt, uint32_t comps, const std::string& where) {
  require(comps == 1 || comps == 2 || comps == 4, where.c_str(), "texel components must be 1, 2 or 4");
  const size_t es = dtype_size(dt);
  const int c = comps == 1 ? 0 : comps == 2 ? 1 : 2;
  if (es == 4) {
    static const VkFormat f[3][3] = {{VK_FORMAT_R32_SFLOAT, VK_FORMAT_R32G32_SFLOAT, VK_FORMAT_R32G32B32A32_SFLOAT},
                                     {VK_FORMAT_R32_SINT, VK_FORMAT_R32G32_SINT, VK_FORMAT_R32G32B32A32_SINT},
                                     {VK_FORMAT_R32_UINT, VK_FORMAT_R32G32_UINT, VK_FORMAT_R32G32B32A32_UINT}};
    return f[st == SampledType::f32 ? 0 : st == SampledType::i32 ? 1 : 2][c];
  }
  if (es == 2) {
    static const VkFormat f[3][3] = {{VK_FORMAT_R16_SFLOAT, VK_FORMAT_R16G16_SFLOAT, VK_FORMAT_R16G16B16A16_SFLOAT},
                                     {VK_FORMAT_R16_SINT, VK_FORMAT_R16G16_SINT, VK_FORMAT_R16G16B16A16_SINT},
                                     {VK_FORMAT_R16_UINT, VK_FORMAT_R16G16_UINT, VK_FORMAT_R16G16B16A16_UINT}};
    return f[st == SampledType::f32 ? 0 : st == SampledType::i32 ? 1 : 2][c];
  }
  static const VkFormat f[3][3] = {{VK_FORMAT_R8_UNORM, VK_FORMAT_R8G8_UNORM, VK_FORMAT_R8G8B8A8_UNORM},
                                   {VK_FORMAT_R8_SINT, VK_FORMAT_R8G8_SINT, VK_FORMAT_R8G8B8A8_SINT},
                                   {VK_FORMAT_R8_UINT, VK_FORMAT_R8G8_UINT, VK_FORMAT_R8G8B8A8_UINT}};
  return f[st == SampledType::f32 ? 0 : st == SampledType::i32 ? 1 : 2][c];
}

void Recorder::dispatch(Pipeline& p, std::initializer_list<Arg> args, const void* push, uint32_t push_bytes,
                        uint32_t gx, uint32_t gy, uint32_t gz, const std::string& label) {
  const std::string where = "dispatch '" + label + "' (" + p.shader + ")";
  const auto& res = p.reflection.resources;
  require(args.size() == res.size(), where.c_str(),
          std::to_string(args.size()) + " arguments given, the shader has " + std::to_string(res.size()) + " bindings");
  require(push_bytes == p.reflection.push_bytes, where.c_str(),
          std::to_string(push_bytes) + " bytes of push constants given, the shader declares " +
              std::to_string(p.reflection.push_bytes));
  const DeviceCaps& caps = ctx_.caps();
  require(gx <= caps.max_workgroup_count[0] && gy <= caps.max_workgroup_count[1] && gz <= caps.max_workgroup_count[2],
          where.c_str(),
          "workgroup count " + std::to_string(gx) + "x" + std::to_string(gy) + "x" + std::to_string(gz) +
              " exceeds the device limit; the input is too large for one dispatch");
  if (gx == 0 || gy == 0 || gz == 0) return;  // empty input: nothing to do
  begin_if_needed();

  std::vector<VkDescriptorBufferInfo> infos(res.size());
  std::vector<VkBufferView> views(res.size());
  std::vector<VkWriteDescriptorSet> writes(res.size());
  size_t i = 0;
  for (const Arg& a : args) {
    const ResourceInfo& r = res[i];
    const std::string binding = "binding " + std::to_string(i) + (r.name.empty() ? "" : " (" + r.name + ")");
    require(a.tensor && a.tensor->view.valid(), where.c_str(), binding + ": tensor has no memory");
    const Tensor& t = *a.tensor;
    VkWriteDescriptorSet& w = writes[i];
    w = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
    w.dstBinding = r.binding;
    w.descriptorCount = 1;
    if (r.kind == ResourceKind::storage_buffer) {
      require(!(r.readonly && a.access != Access::read), where.c_str(),
              binding + " is read-only in the shader but passed as an output");
      const VkDeviceSize range = std::max<VkDeviceSize>(16, (t.view.size + 15) & ~VkDeviceSize(15));
      require(range <= caps.max_storage_buffer_range, where.c_str(),
              binding + ": " + t.describe() + " is " + std::to_string(range >> 20) +
                  " MiB, over the device's maxStorageBufferRange; pass it as a texel buffer or split it");
      infos[i] = {t.view.buffer(), t.view.offset, range};
      w.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
      w.pBufferInfo = &infos[i];
    } else {
      require(r.kind == ResourceKind::storage_texel_buffer || a.access == Access::read, where.c_str(),
              binding + " is a read-only texel buffer but passed as an output");
      VkFormat fmt = texel_format(r.sampled, t.dtype, a.components, where);
      views[i] = Arena::texel_view(ctx_, t.view, fmt, uint32_t(dtype_size(t.dtype) * a.components));
      w.descriptorType = r.kind == ResourceKind::uniform_texel_buffer ? VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER
                                                                      : VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER;
      w.pTexelBufferView = &views[i];
    }
    ++i;
  }
  track(args);

  timestamp_begin(label);
  if (ctx_.vkCmdBeginDebugUtilsLabelEXT) {
    VkDebugUtilsLabelEXT l{VK_STRUCTURE_TYPE_DEBUG_UTILS_LABEL_EXT};
    l.pLabelName = label.c_str();
    ctx_.vkCmdBeginDebugUtilsLabelEXT(cb_, &l);
  }
  vkCmdBindPipeline(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.pipeline);
  if (!writes.empty()) {
    if (ctx_.uses_push_descriptors()) {
      ctx_.vkCmdPushDescriptorSetKHR(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, uint32_t(writes.size()),
                                     writes.data());
    } else {
      if (descriptor_sets_left_ == 0) {
        if (descriptor_pool_) full_pools_.push_back(descriptor_pool_);
        VkDescriptorPoolSize sizes[] = {{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kSetsPerPool * 8},
                                        {VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER, kSetsPerPool * 8},
                                        {VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER, kSetsPerPool * 2}};
        VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        pi.maxSets = kSetsPerPool;
        pi.poolSizeCount = 3;
        pi.pPoolSizes = sizes;
        ESAM_VK_CHECK(vkCreateDescriptorPool(ctx_.device(), &pi, nullptr, &descriptor_pool_));
        descriptor_sets_left_ = kSetsPerPool;
      }
      VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
      ai.descriptorPool = descriptor_pool_;
      ai.descriptorSetCount = 1;
      ai.pSetLayouts = &p.set_layout;
      VkDescriptorSet set;
      ESAM_VK_CHECK_CTX(vkAllocateDescriptorSets(ctx_.device(), &ai, &set), where);
      descriptor_sets_left_--;
      for (auto& w : writes) w.dstSet = set;
      vkUpdateDescriptorSets(ctx_.device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
      vkCmdBindDescriptorSets(cb_, VK_PIPELINE_BIND_POINT_COMPUTE, p.layout, 0, 1, &set, 0, nullptr);
    }
  }
  if (push_bytes) vkCmdPushConstants(cb_, p.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  vkCmdDispatch(cb_, gx, gy, gz);
  if (ctx_.vkCmdEndDebugUtilsLabelEXT) ctx_.vkCmdEndDebugUtilsLabelEXT(cb_);
  timestamp_end();
  stats_.dispatches++;
}

void Recorder::timestamp_begin(const std::string& label) {
  if (!queries_ || !timing_) return;
  if (queries_used_ + 2 > query_capacity_) return;  // batch too long to time every dispatch; the rest is untimed
  vkCmdWriteTimestamp(cb_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, queries_used_);
  query_labels_.push_back(label);
}

void Recorder::timestamp_end() {
  if (!queries_ || !timing_ || query_labels_.size() * 2 != queries_used_ + 2) return;
  vkCmdWriteTimestamp(cb_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries_, queries_used_ + 1);
  queries_used_ += 2;
}

void Recorder::copy(const Tensor& src, const Tensor& dst) {
  require(src.bytes() == dst.bytes(), "Recorder::copy", src.describe() + " and " + dst.describe() + " differ in size");
  if (src.bytes() == 0) return;
  begin_if_needed();
  track({in(src), out(dst)});
  VkBufferCopy c{src.view.offset, dst.view.offset, src.bytes()};
  timestamp_begin("copy");  // transfers are timed like dispatches, so no work is left out of a total
  vkCmdCopyBuffer(cb_, src.view.buffer(), dst.view.buffer(), 1, &c);
  timestamp_end();
  stats_.transfers++;
}

void Recorder::fill(const Tensor& dst, uint32_t value) {
  require(dst.bytes() % 4 == 0, "Recorder::fill", dst.describe() + " is not a whole number of 32-bit words");
  if (dst.bytes() == 0) return;
  begin_if_needed();
  track({out(dst)});
  timestamp_begin("fill");
  vkCmdFillBuffer(cb_, dst.view.buffer(), dst.view.offset, dst.bytes(), value);
  timestamp_end();
  stats_.transfers++;
}

Tensor Recorder::scratch(DType dtype, Shape shape) {
  begin_if_needed();  // a scratch tensor belongs to the batch being recorded
  return scratch_.tensor(dtype, std::move(shape));
}

void Recorder::submit() {
  if (!recording_) return;  // nothing recorded
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cb_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  ESAM_VK_CHECK(vkEndCommandBuffer(cb_));
  recording_ = false;
  ESAM_VK_CHECK(vkResetFences(ctx_.device(), 1, &fence_));
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cb_;
  ESAM_VK_CHECK_CTX(vkQueueSubmit(ctx_.queue(), 1, &si, fence_),
                    "submitting " + std::to_string(stats_.dispatches) + " dispatches");
  submitted_ = true;
}

void Recorder::wait() {
  if (!submitted_) return;
  ESAM_VK_CHECK_CTX(vkWaitForFences(ctx_.device(), 1, &fence_, VK_TRUE, UINT64_MAX), "waiting for the GPU");
  submitted_ = false;
  if (!accumulate_timings_) timings_.clear();
  if (queries_used_ > 0) {
    std::vector<uint64_t> ts(queries_used_);
    ESAM_VK_CHECK(vkGetQueryPoolResults(ctx_.device(), queries_, 0, queries_used_, ts.size() * 8, ts.data(), 8,
                                        VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    const uint32_t bits = ctx_.caps().timestamp_valid_bits;
    const uint64_t mask = bits >= 64 ? ~0ull : ((1ull << bits) - 1);
    const double period = ctx_.caps().timestamp_period_ns;
    for (uint32_t q = 0; q + 1 < queries_used_; q += 2) {
      uint64_t a = ts[q] & mask, b = ts[q + 1] & mask;
      uint64_t d = (b - a) & mask;
      timings_.push_back({query_labels_[q / 2], double(d) * period * 1e-3});
      if (ctx_.profiler().enabled) ctx_.profiler().add(query_labels_[q / 2], a, a + d, period);
    }
  }
}

}  // namespace esam::gpu
