// Test main: creates the shared context and fails any test during which the validation layer reported
// an error.
#include "harness.h"

#include <cmath>
#include <cstdio>
#include <memory>

namespace esam::test {

static std::unique_ptr<gpu::Context> g_ctx;
static std::unique_ptr<gpu::Arena> g_arena;

gpu::Context& ctx() {
  if (!g_ctx) {
    gpu::ContextOptions o = gpu::ContextOptions::from_env();
    o.quiet = true;
    g_ctx = std::make_unique<gpu::Context>(o);
  }
  return *g_ctx;
}

gpu::Arena& arena() {
  if (!g_arena) g_arena = std::make_unique<gpu::Arena>(ctx(), "test", gpu::MemoryKind::device, 16ull << 20);
  return *g_arena;
}

const std::vector<uint32_t> kOddSizes = {0, 1, 2, 3, 5, 7, 13, 31, 61, 67, 127, 257, 1031};

std::vector<float> random_floats(size_t n, uint32_t seed, float lo, float hi) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

std::vector<uint32_t> random_uints(size_t n, uint32_t seed, uint32_t lo, uint32_t hi) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<uint32_t> d(lo, hi);
  std::vector<uint32_t> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

double normalised_error(const std::vector<float>& got, const std::vector<double>& want) {
  if (got.size() != want.size()) return INFINITY;
  double num = 0, den = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    double d = double(got[i]) - want[i];
    num += d * d;
    den += want[i] * want[i];
  }
  return std::sqrt(num) / std::max(std::sqrt(den), 1e-30);
}

double normalised_error(const std::vector<float>& got, const std::vector<float>& want) {
  return normalised_error(got, std::vector<double>(want.begin(), want.end()));
}

void expect_close(const std::vector<float>& got, const std::vector<double>& want, double tol, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  size_t worst = 0;
  double worst_d = -1;
  for (size_t i = 0; i < got.size(); ++i) {
    if (std::isnan(want[i])) {
      EXPECT_TRUE(std::isnan(got[i])) << what << " at " << i;
      continue;
    }
    ASSERT_FALSE(std::isnan(got[i])) << what << ": NaN at " << i;
    double d = std::abs(double(got[i]) - want[i]);
    if (d > worst_d) worst_d = d, worst = i;
  }
  if (got.empty()) return;
  double e = normalised_error(got, want);
  EXPECT_LE(e, tol) << what << ": normalised error " << e << ", worst element " << worst << " got " << got[worst]
                    << " want " << want[worst];
}

// Fails the running test when the validation layer reported errors during it.
class ValidationListener : public ::testing::EmptyTestEventListener {
  uint32_t before_ = 0;
  void OnTestStart(const ::testing::TestInfo&) override { before_ = g_ctx ? g_ctx->validation_errors() : 0; }
  void OnTestEnd(const ::testing::TestInfo& info) override {
    if (g_arena) g_arena->reset();
    uint32_t now = g_ctx ? g_ctx->validation_errors() : 0;
    if (now != before_) {
      ADD_FAILURE() << (now - before_) << " Vulkan validation error(s) during " << info.test_suite_name() << "."
                    << info.name();
    }
  }
};

}  // namespace esam::test

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  ::testing::UnitTest::GetInstance()->listeners().Append(new esam::test::ValidationListener);
  int rc = RUN_ALL_TESTS();
  if (esam::test::g_ctx && esam::test::g_ctx->validation_errors() > 0) {
    std::fprintf(stderr, "FAILED: %u Vulkan validation error(s) in this run\n", esam::test::g_ctx->validation_errors());
    rc = 1;
  }
  esam::test::g_arena.reset();
  esam::test::g_ctx.reset();
  return rc;
}
