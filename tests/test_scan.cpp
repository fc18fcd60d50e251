// Exclusive scan and stream compaction vs the naive references: odd sizes, block boundaries, several
// recursion levels, wrap-around, empty inputs and argument errors.
#include "esam/ops/scan.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/scan_ref.h"

using namespace esam;
using gpu::DType;

namespace {

constexpr uint32_t kPoison = 0xDEADBEEFu;

void run_scan(const std::vector<uint32_t>& data, const ops::ScanTuning& tuning = {}, bool with_total = true) {
  const std::string what = "n=" + std::to_string(data.size()) + " wg=" + std::to_string(tuning.workgroup) +
                           " items=" + std::to_string(tuning.items);
  auto in = test::upload(DType::u32, {int64_t(data.size())}, data);
  auto out = test::upload(DType::u32, {int64_t(data.size())}, std::vector<uint32_t>(data.size(), kPoison));
  auto total = test::upload(DType::u32, {1}, std::vector<uint32_t>{kPoison});
  gpu::Recorder rec(test::ctx());
  ops::exclusive_scan_u32(rec, in, out, with_total ? &total : nullptr, tuning);
  rec.run();
  uint32_t want_total = 0;
  auto want = ref::exclusive_scan(data, &want_total);
  test::expect_equal(test::download<uint32_t>(out), want, what);
  EXPECT_EQ(test::download<uint32_t>(total)[0], with_total ? want_total : kPoison) << what;
}

void run_compact(const std::vector<uint32_t>& flags, const ops::ScanTuning& tuning = {}, DType dt = DType::u32) {
  const std::string what = "n=" + std::to_string(flags.size()) + " wg=" + std::to_string(tuning.workgroup);
  auto f = test::upload(dt, {int64_t(flags.size())}, flags);
  auto idx = test::upload(DType::u32, {int64_t(flags.size())}, std::vector<uint32_t>(flags.size(), kPoison));
  auto count = test::upload(DType::u32, {1}, std::vector<uint32_t>{kPoison});
  gpu::Recorder rec(test::ctx());
  ops::compact(rec, f, idx, count, tuning);
  rec.run();
  auto want = ref::compact(flags);
  ASSERT_EQ(test::download<uint32_t>(count)[0], want.size()) << what;
  want.resize(flags.size(), kPoison);  // nothing may be written past count
  test::expect_equal(test::download<uint32_t>(idx), want, what);
}

// Flags with roughly `keep_percent` % nonzero, the nonzero ones of varying value.
std::vector<uint32_t> random_flags(size_t n, uint32_t seed, uint32_t keep_percent) {
  auto r = test::random_uints(n, seed, 0, 99);
  auto v = test::random_uints(n, seed + 1, 1, 0xFFFFFFFFu);
  for (size_t i = 0; i < n; ++i) r[i] = r[i] < keep_percent ? v[i] : 0;
  return r;
}

}  // namespace

TEST(KernelScan, OddSizes) {
  uint32_t seed = 10;
  for (uint32_t n : test::kOddSizes) run_scan(test::random_uints(n, seed++, 0, 1000));
}

TEST(KernelScan, BlockBoundaries) {
  // The default block is 16 invocations x 64 elements = 1024 elements.
  uint32_t seed = 30;
  for (uint32_t n : {1023u, 1024u, 1025u, 2047u, 2048u, 4099u, 65537u})
    run_scan(test::random_uints(n, seed++, 0, 1000));
}

TEST(KernelScan, SeveralLevels) {
  // 300007 elements: two levels with the default blocks, five with 64-element blocks (300007 -> 4688 -> 74 -> 2 -> 1).
  auto data = test::random_uints(300007, 41, 0, 5000);
  run_scan(data);
  run_scan(data, {16, 4});
}

TEST(KernelScan, TuningVariants) {
  auto data = test::random_uints(20011, 43, 0, 1u << 20);
  for (ops::ScanTuning t : {ops::ScanTuning{2, 4}, {32, 8}, {128, 12}, {256, 64}, {1024, 4}}) run_scan(data, t);
}

TEST(KernelScan, WrapsModulo2To32) {
  run_scan(test::random_uints(10007, 44, 0, 0xFFFFFFFFu));
  run_scan(test::random_uints(10007, 45, 0xFFFFFF00u, 0xFFFFFFFFu), {8, 4});
}

TEST(KernelScan, WithoutTotalAndEmpty) {
  run_scan(test::random_uints(3001, 46, 1, 9), {}, false);
  run_scan({}, {}, true);  // total must become 0
  run_scan({}, {}, false);
}

TEST(KernelScan, ArgumentErrorsAreClear) {
  auto a = test::arena().tensor(DType::u32, {10});
  auto b = test::arena().tensor(DType::u32, {11});
  auto f = test::arena().tensor(DType::f32, {10});
  auto t2 = test::arena().tensor(DType::u32, {2});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { ops::exclusive_scan_u32(rec, a, b, nullptr); }, "differ in size");
  test::expect_error([&] { ops::exclusive_scan_u32(rec, f, f, nullptr); }, "u32");
  test::expect_error([&] { ops::exclusive_scan_u32(rec, a, a, nullptr); }, "overlap");
  test::expect_error([&] { ops::exclusive_scan_u32(rec, a, a, &t2); }, "1-element");
  test::expect_error([&] { ops::exclusive_scan_u32(rec, a, a, nullptr, {48, 0}); }, "power of two");
  test::expect_error([&] { ops::compact(rec, a, t2, t2); }, "at least 10");
}

TEST(KernelCompact, OddSizes) {
  uint32_t seed = 50;
  for (uint32_t n : test::kOddSizes) run_compact(random_flags(n, seed += 2, 40));
}

TEST(KernelCompact, AllNoneAndSparse) {
  run_compact(std::vector<uint32_t>(5003, 7));
  run_compact(std::vector<uint32_t>(5003, 0));
  run_compact(random_flags(70001, 61, 1));
  run_compact(random_flags(70001, 62, 99), {4, 4});
}

TEST(KernelCompact, SeveralLevels) {
  auto flags = random_flags(300007, 63, 50);
  run_compact(flags);
  run_compact(flags, {16, 4});
}

TEST(KernelCompact, SignedFlags) {
  auto flags = random_flags(4099, 64, 30);  // includes values >= 2^31, i.e. negative as i32
  run_compact(flags, {}, DType::i32);
}
