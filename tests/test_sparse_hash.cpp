// Coordinate hash table vs std::map: hits and misses with duplicate keys (smallest row wins), negative
// and extreme coordinates, the overflow path with a tiny capacity and its grow-and-retry, empty tables.
#include <climits>
#include <map>

#include "esam/sparse/sparse_hash.h"
#include "kernel_expect.h"
#include "sparse_test_util.h"

using namespace esam;
using gpu::DType;
using ref::Coord;

namespace {

// The smallest row of keys with each query's coordinate, or -1.
std::vector<int32_t> lookup_ref(const std::vector<Coord>& keys, const std::vector<Coord>& queries) {
  std::map<Coord, int32_t> first;
  for (size_t i = 0; i < keys.size(); ++i) first.emplace(keys[i], int32_t(i));
  std::vector<int32_t> out;
  for (const auto& q : queries) {
    auto it = first.find(q);
    out.push_back(it == first.end() ? -1 : it->second);
  }
  return out;
}

std::vector<int32_t> gpu_lookup(const std::vector<Coord>& keys, const std::vector<Coord>& queries,
                                uint32_t capacity = 0) {
  auto k = test::upload_coords(keys);
  auto q = test::upload_coords(queries);
  auto out = test::arena().tensor(DType::i32, {int64_t(queries.size())});
  gpu::Recorder rec(test::ctx());
  auto h = sparse::hash_build(rec, k, capacity);
  sparse::hash_lookup(rec, h, q, out);
  EXPECT_EQ(sparse::hash_overflow_count(rec, h), 0u);
  return test::download<int32_t>(out);
}

// Keys with many duplicates in a small box around the origin (negative coordinates included).
std::vector<Coord> duplicate_keys(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int32_t> d(-7, 6);
  std::vector<Coord> k(n);
  for (auto& c : k) c = {d(rng), d(rng), d(rng)};
  return k;
}

}  // namespace

TEST(KernelSparseHash, LookupWithDuplicatesKeepsSmallestRow) {
  const auto keys = duplicate_keys(5000, 1);  // 14³ = 2744 cells: most coordinates repeat
  auto queries = keys;
  const auto misses = test::random_coords(700, 2, 1, -9, 18);  // partly inside, partly outside the box
  queries.insert(queries.end(), misses.begin(), misses.end());
  const auto want = lookup_ref(keys, queries);
  test::expect_equal(gpu_lookup(keys, queries), want, "lookup");
  test::expect_equal(gpu_lookup(keys, queries), want, "lookup rerun");
  test::expect_equal(gpu_lookup(keys, queries, 1u << 16), want, "lookup, sparse table");
}

TEST(KernelSparseHash, ExtremeCoordinates) {
  std::vector<Coord> keys = {{1 << 20, -(1 << 20), 0},
                             {-(1 << 20), 1 << 20, (1 << 20) - 1},
                             {INT_MAX, INT_MIN, 0},
                             {INT_MIN, INT_MIN, INT_MIN},
                             {0, 0, 0},
                             {-1, -1, -1},
                             {1 << 20, -(1 << 20), 0}};
  const auto near = test::random_coords(500, 3, 1, (1 << 20) - 10, 20);
  keys.insert(keys.end(), near.begin(), near.end());
  std::vector<Coord> queries = keys;
  queries.push_back({(1 << 20) + 1, -(1 << 20), 0});
  queries.push_back({-(1 << 20), -(1 << 20), 0});
  queries.push_back({INT_MAX, INT_MAX, INT_MAX});
  test::expect_equal(gpu_lookup(keys, queries), lookup_ref(keys, queries));
}

TEST(KernelSparseHash, OverflowIsDetectedAndRegrown) {
  const auto keys = test::random_coords(100, 4, 1, -50, 100);
  auto k = test::upload_coords(keys);
  {
    gpu::Recorder rec(test::ctx());
    auto h = sparse::hash_build(rec, k, 16);  // 100 distinct keys, 16 slots: 84 cannot be placed
    EXPECT_EQ(sparse::hash_overflow_count(rec, h), 84u);
  }
  auto q = test::upload_coords(keys);
  auto out = test::arena().tensor(DType::i32, {100});
  gpu::Recorder rec(test::ctx());
  auto h = sparse::hash_build_checked(rec, test::arena(), k, 16);
  EXPECT_GE(h.capacity, 128u);
  sparse::hash_lookup(rec, h, q, out);
  rec.run();
  test::expect_equal(test::download<int32_t>(out), lookup_ref(keys, keys));
  EXPECT_EQ(sparse::hash_capacity(100), 256u);
  EXPECT_EQ(sparse::hash_capacity(0), 16u);
}

TEST(KernelSparseHash, EmptyAndSingle) {
  test::expect_equal(gpu_lookup({}, {{0, 0, 0}, {-3, 2, 1}}), {-1, -1});
  test::expect_equal(gpu_lookup({{-3, 2, 1}}, {{0, 0, 0}, {-3, 2, 1}}), {-1, 0});
  test::expect_equal(gpu_lookup({{-3, 2, 1}}, {}), {});
}

TEST(KernelSparseHash, ArgumentErrorsAreClear) {
  auto k = test::arena().tensor(DType::i32, {10, 4});
  auto bad = test::arena().tensor(DType::i32, {10, 3});
  auto out = test::arena().tensor(DType::i32, {9});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { sparse::hash_build(rec, k, 24); }, "power of two");
  test::expect_error([&] { sparse::hash_build(rec, bad); }, "i32 [n, 4]");
  auto h = sparse::hash_build(rec, k);
  test::expect_error([&] { sparse::hash_lookup(rec, h, k, out); }, "10 elements");
}
