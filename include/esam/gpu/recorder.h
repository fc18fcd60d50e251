#pragma once
// Records dispatches into one command buffer. Each dispatch declares what it reads and writes; barriers
// are derived from that (only on read-after-write, write-after-read and write-after-write over overlapping
// ranges). submit() sends the batch with a fence; the recorder's transient arena, descriptor pool and
// timestamp queries are recycled once that fence has signalled (at the next recording after wait()).
#include <vulkan/vulkan.h>

#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include "esam/gpu/arena.h"
#include "esam/gpu/pipeline.h"
#include "esam/gpu/tensor.h"

namespace esam::gpu {

class Context;

enum class Access : uint8_t { read, write, read_write };

// A kernel argument. When the shader declares the binding as a texel buffer, `components` (1, 2 or 4)
// picks the view format (with the tensor's dtype and the shader's sampled type).
struct Arg {
  const Tensor* tensor = nullptr;
  Access access = Access::read;
  uint32_t components = 1;
};
inline Arg in(const Tensor& t, uint32_t components = 1) { return {&t, Access::read, components}; }
inline Arg out(const Tensor& t) { return {&t, Access::write, 1}; }
inline Arg inout(const Tensor& t) { return {&t, Access::read_write, 1}; }

struct DispatchTiming {
  std::string label;
  double gpu_us = 0;
};

struct RecorderStats {
  uint32_t dispatches = 0, barriers = 0, transfers = 0;
};

class Recorder {
 public:
  explicit Recorder(Context& ctx, VkDeviceSize scratch_block_bytes = 32ull << 20);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  Context& context() const { return ctx_; }

  // Records one dispatch of `groups` workgroups. `push` must be exactly the shader's push-constant size.
  void dispatch(Pipeline& p, std::initializer_list<Arg> args, const void* push, uint32_t push_bytes, uint32_t gx,
                uint32_t gy, uint32_t gz, const std::string& label);
  template <class P>
  void dispatch(Pipeline& p, std::initializer_list<Arg> args, const P& push, uint32_t gx, uint32_t gy, uint32_t gz,
                const std::string& label) {
    dispatch(p, args, &push, sizeof(P), gx, gy, gz, label);
  }
  void dispatch(Pipeline& p, std::initializer_list<Arg> args, uint32_t gx, uint32_t gy, uint32_t gz,
                const std::string& label) {
    dispatch(p, args, nullptr, 0, gx, gy, gz, label);
  }

  void copy(const Tensor& src, const Tensor& dst);  // whole tensor, same byte size
  void fill(const Tensor& dst, uint32_t value);     // 32-bit pattern; byte size multiple of 4

  // Memory from the per-batch transient arena, valid until the next recording after wait().
  Tensor scratch(DType dtype, Shape shape);
  Arena& scratch_arena() { return scratch_; }

  // Timestamps around every dispatch (also on when the context profiles).
  void set_timing(bool on) { timing_ = on; }
  const std::vector<DispatchTiming>& timings() const { return timings_; }  // of the last waited batch
  // With accumulation on, each waited batch appends to timings() instead of replacing them (benchmarks of
  // work that submits several batches itself, e.g. a down-sampling map build).
  void accumulate_timings(bool on) { accumulate_timings_ = on; }
  void clear_timings() { timings_.clear(); }

  void submit();
  void wait();
  void run() {
    submit();
    wait();
  }
  bool in_flight() const { return submitted_; }
  const RecorderStats& stats() const { return stats_; }  // of the current/last batch

  struct Range {
    VkBuffer buffer;
    VkDeviceSize begin, end;
  };

 private:
  void begin_if_needed();
  void track(std::initializer_list<Arg> args);
  void barrier();
  void timestamp_begin(const std::string& label);
  void timestamp_end();

  Context& ctx_;
  Arena scratch_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cb_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  VkDescriptorPool descriptor_pool_ = VK_NULL_HANDLE;
  uint32_t descriptor_sets_left_ = 0;
  std::vector<VkDescriptorPool> full_pools_;
  VkQueryPool queries_ = VK_NULL_HANDLE;
  uint32_t query_capacity_ = 0, queries_used_ = 0;
  std::vector<std::string> query_labels_;
  std::vector<DispatchTiming> timings_;
  bool timing_ = false, accumulate_timings_ = false;
  bool recording_ = false, submitted_ = false;
  std::vector<Range> pending_reads_, pending_writes_;
  RecorderStats stats_;
};

}  // namespace esam::gpu
