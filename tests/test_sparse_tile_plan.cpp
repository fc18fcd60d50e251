// Tile plans of kernel maps vs a CPU stable sort: for every (part, row) entry e = q·n_out + row the key
// (q << part_volume) | mask (bit j = the row has offset q·part_volume + j), the order = entries sorted by key,
// ties in entry order. Both paths (the one-workgroup kernel of CPU drivers and the key kernel + radix
// argsort) must give exactly that order; identity, unplanned and empty maps get no plan.
#include <algorithm>
#include <numeric>
#include <random>

#include "esam/sparse/sparse_kernel_map.h"
#include "esam/sparse/sparse_tile_plan.h"
#include "kernel_expect.h"
#include "sparse_test_util.h"

using namespace esam;
using gpu::DType;

namespace {

std::vector<uint32_t> reference_order(const std::vector<int32_t>& nbr, uint32_t n_out, uint32_t volume, uint32_t pv) {
  const uint32_t parts = (volume + pv - 1) / pv;
  std::vector<uint32_t> key(size_t(parts) * n_out);
  for (uint32_t q = 0; q < parts; ++q)
    for (uint32_t o = 0; o < n_out; ++o) {
      uint32_t mask = 0;
      for (uint32_t k = q * pv; k < std::min(volume, (q + 1) * pv); ++k)
        if (nbr[size_t(o) * volume + k] >= 0) mask |= 1u << (k - q * pv);
      key[size_t(q) * n_out + o] = (q << pv) | mask;
    }
  std::vector<uint32_t> order(key.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return key[a] < key[b]; });
  return order;
}

std::vector<int32_t> random_table(uint32_t n_out, uint32_t volume, double density, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<int32_t> nbr(size_t(n_out) * volume, -1);
  for (size_t e = 0; e < nbr.size(); ++e)
    if (u(rng) < density) nbr[e] = int32_t(rng() % 1000);
  return nbr;
}

void check_plan(uint32_t n_out, uint32_t volume, uint32_t pv, double density, uint32_t seed) {
  const auto nbr = random_table(n_out, volume, density, seed);
  const auto want = reference_order(nbr, n_out, volume, pv);
  for (uint32_t small_max : {sparse::kTilePlanSmallMax, 0u}) {
    const std::string what = "n_out=" + std::to_string(n_out) + " volume=" + std::to_string(volume) +
                             " pv=" + std::to_string(pv) + (small_max ? " (one workgroup)" : " (radix argsort)");
    sparse::KernelMap m;
    m.volume = volume;
    m.n_in = 1000;
    m.n_out = n_out;
    m.neighbors = test::upload(DType::i32, {int64_t(n_out), int64_t(volume)}, nbr);
    gpu::Recorder rec(test::ctx());
    sparse::plan_tiles(rec, test::arena(), m, pv, small_max);
    rec.run();
    ASSERT_EQ(m.part_volume, pv) << what;
    ASSERT_EQ(m.parts, (volume + pv - 1) / pv) << what;
    ASSERT_EQ(m.order.numel(), int64_t(want.size())) << what;
    test::expect_equal(test::download<uint32_t>(m.order), want, what);
  }
}

}  // namespace

TEST(KernelSparseTilePlan, MatchesStableSortOnEveryPath) {
  uint32_t seed = 40;
  // The K = 2 maps in one part (the default) and in two; 3³ in parts of 9 and 27 offsets (the latter takes the
  // radix path on every device: 2^27 keys); 5³ in parts of 25; sparse and dense tables.
  const uint32_t cases[][3] = {{8, 8, 0}, {8, 4, 0}, {27, 9, 0}, {27, 27, 0}, {27, 1, 0}, {125, 25, 0}};
  for (const auto& c : cases)
    for (uint32_t n_out : {1u, 37u, 1000u})
      for (double density : {0.15, 0.6}) check_plan(n_out, c[0], c[1], density, seed += 3);
}

TEST(KernelSparseTilePlan, LongerThanOneStepAndManyEqualKeys) {
  // Most rows share a key (every pair present), so the stable ties span many placement steps.
  check_plan(3000, 8, 8, 1.0, 90);
  check_plan(3000, 27, 9, 0.0, 91);
  check_plan(4099, 27, 9, 0.3, 92);
  // Past the one-workgroup path's loop budget per lane (a conservative bound): the radix path takes over
  // with the same order.
  check_plan(40000, 8, 8, 0.5, 93);
}

TEST(KernelSparseTilePlan, BuildersPlanOnlySmallUpMaps) {
  for (uint32_t n : {700u, sparse::kTilePlanMaxUpRows + 300}) {
    const auto c = test::random_coords(n, 5 + n, 2, -30, 40);
    auto t = test::upload_coords(c);
    gpu::Recorder rec(test::ctx());
    auto sub = sparse::submanifold_map(rec, test::arena(), t, 2, 3);
    auto down = sparse::downsample_map(rec, test::arena(), t, 2);
    auto up = sparse::upsample_map(rec, test::arena(), down.coords, t, 2);
    rec.run();
    EXPECT_EQ(sub.parts, 0u) << "3³ maps keep the pair-list kernel";
    EXPECT_EQ(down.map.parts, 0u) << "down-sampling maps keep the pair-list kernel";
    if (n > sparse::kTilePlanMaxUpRows) {
      EXPECT_EQ(up.parts, 0u) << "large up-sampling maps are not planned";
      continue;
    }
    ASSERT_EQ(up.parts, 1u);
    ASSERT_EQ(up.part_volume, 8u);
    const auto nbr = test::download<int32_t>(up.neighbors);
    test::expect_equal(test::download<uint32_t>(up.order), reference_order(nbr, up.n_out, 8, 8), "builder plan");
  }
}

TEST(KernelSparseTilePlan, NoPlanForIdentityOrEmptyMapsAndBadPartSizes) {
  gpu::Recorder rec(test::ctx());
  sparse::KernelMap identity;
  identity.volume = 1;
  identity.n_in = identity.n_out = 5;
  identity.identity = true;
  sparse::plan_tiles(rec, test::arena(), identity, 8);
  EXPECT_EQ(identity.parts, 0u);
  sparse::KernelMap empty;
  empty.volume = 8;
  empty.neighbors = test::arena().tensor(DType::i32, {0, 8});
  sparse::plan_tiles(rec, test::arena(), empty, 8);
  EXPECT_EQ(empty.parts, 0u);
  sparse::KernelMap m;
  m.volume = 8;
  m.n_out = 3;
  m.neighbors = test::upload(DType::i32, {3, 8}, std::vector<int32_t>(24, -1));
  EXPECT_THROW(sparse::plan_tiles(rec, test::arena(), m, 29), Error);
}
