// Runtime behaviour: derived barriers, arena sub-allocation, pipeline cache, dispatch checks, profiler,
// validation counting and device selection.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <set>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "esam/gpu/caps.h"
#include "esam/ops/gemm.h"
#include "harness.h"
#include "kernel_expect.h"

using namespace esam;
using gpu::DType;
using test::error_of;

namespace {

void copy_kernel(gpu::Recorder& rec, const gpu::Tensor& src, const gpu::Tensor& dst) {
  auto& p = rec.context().pipeline("copy_u32x4", {{"local_size_x", 64}});
  const uint32_t n4 = uint32_t(src.bytes() / 16);
  rec.dispatch(p, {gpu::in(src, 4), gpu::out(dst)}, n4, (n4 + 255) / 256, 1, 1, "copy");
}

}  // namespace

TEST(RuntimeRecorder, BarriersOnlyOnHazards) {
  auto a = test::upload(DType::u32, {64}, test::random_uints(64, 1, 0, 1000));
  auto b = test::arena().tensor(DType::u32, {64});
  auto c = test::arena().tensor(DType::u32, {64});
  auto d = test::arena().tensor(DType::u32, {64});
  gpu::Recorder rec(test::ctx());
  copy_kernel(rec, a, b);
  copy_kernel(rec, a, c);  // read-after-read, disjoint writes: no barrier
  EXPECT_EQ(rec.stats().barriers, 0u);
  copy_kernel(rec, b, d);  // read-after-write of b
  EXPECT_EQ(rec.stats().barriers, 1u);
  copy_kernel(rec, c, b);  // write-after-read of b
  EXPECT_EQ(rec.stats().barriers, 2u);
  copy_kernel(rec, a, c);  // write-after-read of c
  EXPECT_EQ(rec.stats().barriers, 3u);
  rec.run();
  EXPECT_EQ(test::download<uint32_t>(d), test::download<uint32_t>(a));
  EXPECT_EQ(test::download<uint32_t>(b), test::download<uint32_t>(a));
}

TEST(RuntimeRecorder, ReusableAfterWaitAndScratchRecycled) {
  gpu::Recorder rec(test::ctx());
  auto src = test::upload(DType::u32, {256}, test::random_uints(256, 2, 0, 1u << 30));
  for (int round = 0; round < 3; ++round) {
    auto tmp = rec.scratch(DType::u32, {256});
    auto dst = rec.scratch(DType::u32, {256});
    copy_kernel(rec, src, tmp);
    copy_kernel(rec, tmp, dst);
    rec.run();
    EXPECT_EQ(test::download<uint32_t>(dst), test::download<uint32_t>(src));
  }
  EXPECT_EQ(rec.scratch_arena().block_count(), 1u);
}

TEST(RuntimeRecorder, FillAndCopy) {
  auto a = test::arena().tensor(DType::u32, {37});
  auto b = test::arena().tensor(DType::u32, {37});
  gpu::Recorder rec(test::ctx());
  rec.fill(a, 7u);
  rec.copy(a, b);
  rec.run();
  EXPECT_EQ(test::download<uint32_t>(b), std::vector<uint32_t>(37, 7u));
}

TEST(RuntimeArena, SubAllocatesFromOneBlockAndAligns) {
  gpu::Arena arena(test::ctx(), "t", gpu::MemoryKind::device, 1u << 20);
  std::vector<gpu::Tensor> ts;
  for (int i = 0; i < 100; ++i) ts.push_back(arena.tensor(DType::f32, {int64_t(i + 1)}));
  EXPECT_EQ(arena.block_count(), 1u);
  for (size_t i = 0; i + 1 < ts.size(); ++i) {
    EXPECT_EQ(ts[i].view.offset % 256, 0u);
    EXPECT_LE(ts[i].view.offset + ts[i].view.size, ts[i + 1].view.offset);
  }
  auto big = arena.tensor(DType::f32, {1 << 20});  // 4 MiB: larger than a block, gets its own
  EXPECT_EQ(arena.block_count(), 2u);
  EXPECT_GE(arena.peak_bytes(), big.bytes());
  arena.reset();
  EXPECT_EQ(arena.bytes_in_use(), 0u);
  auto again = arena.tensor(DType::f32, {10});
  EXPECT_EQ(again.view.offset, 0u);
  EXPECT_EQ(arena.block_count(), 2u);
}

// Device memory is counted at every block allocation and release, and a block beyond the limit is a clear
// error before anything is allocated (a frame too large for the device, not a driver failure or an OOM kill).
TEST(RuntimeArena, DeviceMemoryIsCountedAndLimited) {
  gpu::ContextOptions o = gpu::ContextOptions::from_env();
  o.device_memory_limit = 48ull << 20;
  o.quiet = true;
  gpu::Context c(o);
  EXPECT_EQ(c.device_memory_limit(), 48ull << 20);
  const uint64_t before = c.device_bytes_allocated();
  {
    gpu::Arena arena(c, "limited", gpu::MemoryKind::device, 8ull << 20);
    arena.tensor(DType::f32, {1 << 20});  // 4 MiB: one 8 MiB block
    EXPECT_GE(c.device_bytes_allocated(), before + (8ull << 20));
    const std::string msg = error_of([&] { arena.tensor(DType::f32, {int64_t(16) << 20}); });  // 64 MiB more
    EXPECT_NE(msg.find("over the 48 MiB"), std::string::npos) << msg;
    EXPECT_NE(msg.find("limited"), std::string::npos) << msg;
  }
  EXPECT_EQ(c.device_bytes_allocated(), before);  // released with the arena
  gpu::ContextOptions d = gpu::ContextOptions::from_env();
  d.quiet = true;
  gpu::Context dc(d);
  EXPECT_GT(dc.device_memory_limit(), 0u);
  if (dc.caps().vk_type != VK_PHYSICAL_DEVICE_TYPE_CPU)
    EXPECT_LE(dc.device_memory_limit(), dc.caps().device_local_heap_bytes);
}

TEST(RuntimeArena, NegativeShapeIsAnError) {
  EXPECT_NE(error_of([] { test::arena().tensor(DType::f32, {3, -1}); }).find("negative"), std::string::npos);
}

TEST(RuntimePipeline, CachedBySpecializationConstants) {
  auto& ctx = test::ctx();
  auto& p1 = ctx.pipeline("copy_u32x4", {{"local_size_x", 64}});
  auto& p2 = ctx.pipeline("copy_u32x4", {{"local_size_x", 64}});
  auto& p3 = ctx.pipeline("copy_u32x4", {{"local_size_x", 32}});
  EXPECT_EQ(&p1, &p2);
  EXPECT_NE(&p1, &p3);
  ASSERT_EQ(p1.reflection.resources.size(), 2u);
  EXPECT_EQ(p1.reflection.resources[0].kind, gpu::ResourceKind::uniform_texel_buffer);
  EXPECT_EQ(p1.reflection.resources[0].sampled, gpu::SampledType::u32);
  EXPECT_EQ(p1.reflection.resources[1].kind, gpu::ResourceKind::storage_buffer);
  EXPECT_EQ(p1.reflection.push_bytes, 4u);
  EXPECT_NE(error_of([&] { ctx.pipeline("no_such_kernel"); }).find("no embedded shader named 'no_such_kernel'"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              ctx.pipeline("copy_u32x4", {{"NO_SUCH", 1}});
            }).find("copy_u32x4 has no specialization constant named 'NO_SUCH' (known: local_size_x)"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              ctx.pipeline("copy_u32x4", {{"local_size_x", 64}, {"local_size_x", 32}});
            }).find("given twice"),
            std::string::npos);
  auto& g = ctx.pipeline("gemm", {});
  EXPECT_EQ(g.reflection.push_bytes, 13u * 4u);
  EXPECT_EQ(g.reflection.resources.size(), 4u);
  // Spec constants by the names the shader declares (shaders/gemm.comp), the workgroup size as local_size_x.
  const std::map<std::string, uint32_t> gemm_constants = {
      {"local_size_x", 0}, {"TM", 1}, {"EPILOGUE", 2}, {"HAS_BIAS", 3}, {"VEC4", 4}, {"TN4", 5}, {"LANES_ON_M", 6}};
  EXPECT_EQ(g.reflection.spec_constants, gemm_constants);
  const size_t before = ctx.pipeline_count();
  auto& g1 = ctx.pipeline("gemm", {{"TM", 16}, {"VEC4", 1}});
  auto& g2 = ctx.pipeline("gemm", {{"VEC4", 1}, {"TM", 16}});  // the order of the names does not matter
  EXPECT_EQ(&g1, &g2);
  EXPECT_EQ(ctx.pipeline_count(), before + 1);
}

TEST(RuntimeRecorder, DispatchArgumentChecks) {
  auto a = test::arena().tensor(DType::u32, {16});
  gpu::Recorder rec(test::ctx());
  auto& p = test::ctx().pipeline("copy_u32x4", {{"local_size_x", 64}});
  uint32_t n4 = 4;
  EXPECT_NE(
      error_of([&] { rec.dispatch(p, {gpu::in(a, 4)}, n4, 1, 1, 1, "x"); }).find("1 arguments given, the shader has 2"),
      std::string::npos);
  uint64_t wrong = 4;
  EXPECT_NE(error_of([&] {
              rec.dispatch(p, {gpu::in(a, 4), gpu::out(a)}, wrong, 1, 1, 1, "x");
            }).find("push constants"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              rec.dispatch(p, {gpu::out(a), gpu::out(a)}, n4, 1, 1, 1, "x");
            }).find("read-only texel"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              rec.dispatch(p, {gpu::in(a, 4), gpu::out(a)}, n4, 1u << 20, 1, 1, "x");
            }).find("exceeds the device limit"),
            std::string::npos);
  // A storage binding larger than maxStorageBufferRange is refused with a clear message.
  const uint64_t limit = test::ctx().caps().max_storage_buffer_range;
  if (limit < (1ull << 30)) {
    gpu::Arena big(test::ctx(), "big", gpu::MemoryKind::device, 1u << 20);
    auto huge = big.tensor(DType::u32, {int64_t(limit / 4 + 16)});
    EXPECT_NE(error_of([&] {
                rec.dispatch(p, {gpu::in(a, 4), gpu::out(huge)}, n4, 1, 1, 1, "x");
              }).find("maxStorageBufferRange"),
              std::string::npos);
  }
}

TEST(RuntimeContext, UploadSizeChecked) {
  auto a = test::arena().tensor(DType::f32, {4});
  std::vector<float> v(5, 1.f);
  EXPECT_NE(error_of([&] { test::ctx().upload(a, v.data(), v.size() * 4); }).find("do not fit"), std::string::npos);
}

TEST(RuntimeProfiler, TimestampsPerDispatchAndTrace) {
  auto A = test::upload(DType::f32, {64, 32}, test::random_floats(64 * 32, 3));
  auto C = test::arena().tensor(DType::f32, {64, 64});
  gpu::Recorder rec(test::ctx());
  rec.set_timing(true);
  ops::gemm(rec, A, A, nullptr, C);
  ops::gemm(rec, A, A, nullptr, C);
  rec.run();
  if (!test::ctx().caps().timestamps) GTEST_SKIP() << "device has no timestamps";
  ASSERT_EQ(rec.timings().size(), 2u);
  EXPECT_EQ(rec.timings()[0].label, "gemm");
  EXPECT_GT(rec.timings()[1].gpu_us, 0.0);

  gpu::Profiler prof;
  prof.add("a", 1000, 3000, 1.0);
  prof.add("a", 5000, 6000, 1.0);
  prof.add("b", 7000, 7500, 1.0);
  EXPECT_EQ(prof.stats().at("a").calls, 2u);
  EXPECT_DOUBLE_EQ(prof.stats().at("a").total_us, 3.0);
  EXPECT_NE(prof.table().find("a"), std::string::npos);
  const std::string path = ::testing::TempDir() + "esam_trace_test.json";
  prof.write_trace(path);
  std::ifstream f(path);
  auto j = nlohmann::json::parse(f);
  ASSERT_EQ(j["traceEvents"].size(), 3u);
  EXPECT_EQ(j["traceEvents"][2]["name"], "b");
  EXPECT_DOUBLE_EQ(j["traceEvents"][2]["ts"].get<double>(), 6.0);
  std::remove(path.c_str());
}

TEST(RuntimeValidation, LayerReportsErrorsToTheCounter) {
  gpu::ContextOptions o;
  o.validation = true;
  o.quiet = true;
  gpu::Context c(o);
  EXPECT_EQ(c.validation_errors(), 0u);
  VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  bi.size = 0;  // invalid usage: VUID-VkBufferCreateInfo-size-00912
  bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  VkBuffer b = VK_NULL_HANDLE;
  testing::internal::CaptureStderr();
  VkResult r = vkCreateBuffer(c.device(), &bi, nullptr, &b);
  std::string err = testing::internal::GetCapturedStderr();
  if (r == VK_SUCCESS && b) vkDestroyBuffer(c.device(), b, nullptr);
  EXPECT_GE(c.validation_errors(), 1u);
  EXPECT_NE(err.find("validation error"), std::string::npos);
}

TEST(RuntimeDevice, SelectionByTypeIndexAndName) {
  std::vector<gpu::DeviceCaps> devs(3);
  devs[0].index = 0, devs[0].name = "llvmpipe", devs[0].vk_type = VK_PHYSICAL_DEVICE_TYPE_CPU, devs[0].type = "cpu";
  devs[1].index = 1, devs[1].name = "Intel UHD", devs[1].vk_type = VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU,
  devs[1].type = "integrated";
  devs[2].index = 2, devs[2].name = "NVIDIA H100", devs[2].vk_type = VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU,
  devs[2].type = "discrete";
  EXPECT_EQ(gpu::pick_device(devs, ""), 2u);
  EXPECT_EQ(gpu::pick_device(devs, "0"), 0u);
  EXPECT_EQ(gpu::pick_device(devs, "intel"), 1u);
  EXPECT_NE(error_of([&] { gpu::pick_device(devs, "7"); }).find("out of range"), std::string::npos);
  std::string e = error_of([&] { gpu::pick_device(devs, "radeon"); });
  EXPECT_NE(e.find("no device name contains \"radeon\""), std::string::npos);
  EXPECT_NE(e.find("NVIDIA H100"), std::string::npos);
  EXPECT_NE(error_of([&] { gpu::pick_device({}, ""); }).find("no Vulkan device"), std::string::npos);
}

TEST(RuntimeDevice, CapsAreSane) {
  const auto& c = test::ctx().caps();
  EXPECT_FALSE(c.name.empty());
  EXPECT_GT(c.subgroup_size, 0u);
  EXPECT_GE(c.max_storage_buffer_range, 1u << 27);
  EXPECT_GE(c.max_push_constants, 128u);
  auto j = nlohmann::json::parse(gpu::caps_to_json(c, true));
  EXPECT_EQ(j["name"], c.name);
  EXPECT_EQ(j["subgroup"]["size"], c.subgroup_size);
  EXPECT_EQ(j["limits"]["max_loop_iterations"], c.max_loop_iterations);
}

// The CPU-driver policy is set once when the device is probed: a loop limit with a budget under it, and
// one-subgroup workgroups; GPUs have neither.
TEST(RuntimeDevice, DriverPolicyFollowsTheDeviceType) {
  const auto& c = test::ctx().caps();
  const bool cpu = c.vk_type == VK_PHYSICAL_DEVICE_TYPE_CPU;
  EXPECT_EQ(c.max_loop_iterations != 0, cpu);
  EXPECT_EQ(c.one_subgroup_workgroups, cpu);
  EXPECT_LT(c.loop_budget, cpu ? c.max_loop_iterations : 1u);
  EXPECT_EQ(c.loops_within_budget(c.loop_budget + 1), !cpu);
  EXPECT_TRUE(c.loops_within_budget(c.loop_budget));
  EXPECT_EQ(c.loops_below_budget(c.loop_budget), !cpu);
}

// CPU drivers: with the option on, the context finds the driver's compute workers (the threads that ran its
// calibration dispatch) and pins each to its own CPU, leaving the calling thread free; off (the default) it
// touches nothing.
TEST(RuntimeContext, CpuDriverWorkersPinnedToDistinctCpus) {
  EXPECT_FALSE(gpu::ContextOptions{}.pin_cpu_driver_threads);
  gpu::ContextOptions on_by_default;
  on_by_default.pin_cpu_driver_threads = true;
  gpu::ContextOptions on = gpu::ContextOptions::from_env(on_by_default);  // ESAM_PIN_CPU_THREADS=0 still wins
  on.quiet = true;
  const std::vector<int> allowed = gpu::thread_cpus(0);
  if (test::ctx().caps().vk_type != VK_PHYSICAL_DEVICE_TYPE_CPU || allowed.size() < 2 || !on.pin_cpu_driver_threads)
    GTEST_SKIP() << "needs a CPU driver, 2 or more CPUs and pinning on";
  const gpu::Context c(on);
  if (const char* t = std::getenv("LP_NUM_THREADS"); t && std::atoi(t) < 2) GTEST_SKIP() << "LP_NUM_THREADS < 2";
  const auto& pin = c.driver_threads();
  ASSERT_GE(pin.workers.size(), 2u) << pin.note;
  ASSERT_EQ(pin.cpus.size(), pin.workers.size());
  std::set<int> distinct;
  for (size_t i = 0; i < pin.workers.size(); ++i) {
    EXPECT_EQ(gpu::thread_cpus(pin.workers[i]), std::vector<int>{pin.cpus[i]}) << "worker " << pin.workers[i];
    EXPECT_NE(std::find(allowed.begin(), allowed.end(), pin.cpus[i]), allowed.end());
    distinct.insert(pin.cpus[i]);
  }
  EXPECT_EQ(distinct.size(), std::min(pin.workers.size(), allowed.size()));
  EXPECT_EQ(gpu::thread_cpus(0), allowed);  // the calling thread is left as it was

  gpu::ContextOptions off = gpu::ContextOptions::from_env();
  off.pin_cpu_driver_threads = false;
  off.quiet = true;
  gpu::Context unpinned(off);
  EXPECT_TRUE(unpinned.driver_threads().workers.empty());
  EXPECT_TRUE(unpinned.driver_threads().cpus.empty());
}
