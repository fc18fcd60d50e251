// Merge similarity matrix vs a CPU reference written from docs/inference.md §7.4.
#include <algorithm>
#include <random>

#include "esam/ops/similarity.h"
#include "harness.h"

using namespace esam;
using gpu::DType;

namespace {

std::vector<float> random_boxes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> c(-1.f, 1.f), s(0.05f, 1.5f);
  std::vector<float> b;
  for (size_t i = 0; i < n; ++i) {
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = c(rng), hi[a] = lo[a] + s(rng);
    b.insert(b.end(), {lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]});
  }
  return b;
}

std::vector<double> reference(const std::vector<float>& F, const std::vector<float>& f, const std::vector<float>& B,
                              const std::vector<float>& b, const std::vector<int32_t>* L, const std::vector<int32_t>* l,
                              size_t M, size_t K, size_t D) {
  std::vector<double> out(M * K);
  for (size_t m = 0; m < M; ++m)
    for (size_t k = 0; k < K; ++k) {
      double dot = 0, overlap = 1, vm = 1, vk = 1;
      for (size_t d = 0; d < D; ++d) dot += double(F[m * D + d]) * f[k * D + d];
      for (int a = 0; a < 3; ++a) {
        const double m1 = B[m * 6 + a], m2 = B[m * 6 + 3 + a], k1 = b[k * 6 + a], k2 = b[k * 6 + 3 + a];
        overlap *= std::max(0.0, std::min(m2, k2) - std::max(m1, k1));
        vm *= m2 - m1;
        vk *= k2 - k1;
      }
      double c = std::max(dot * (overlap / std::max(vm + vk - overlap, 1e-6)), 0.0);
      if (L && (*L)[m] != (*l)[k]) c = 0;
      out[m * K + k] = c;
    }
  return out;
}

void run(size_t M, size_t K, size_t D, bool labels, uint32_t seed) {
  auto F = test::random_floats(M * D, seed), f = test::random_floats(K * D, seed + 1);
  auto B = random_boxes(M, seed + 2), b = random_boxes(K, seed + 3);
  std::vector<int32_t> L(M), l(K);
  for (size_t i = 0; i < M; ++i) L[i] = int32_t(i % 3);
  for (size_t i = 0; i < K; ++i) l[i] = int32_t(i % 2);
  auto tF = test::upload(DType::f32, {int64_t(M), int64_t(D)}, F);
  auto tf = test::upload(DType::f32, {int64_t(K), int64_t(D)}, f);
  auto tB = test::upload(DType::f32, {int64_t(M), 6}, B);
  auto tb = test::upload(DType::f32, {int64_t(K), 6}, b);
  auto tL = test::upload(DType::i32, {int64_t(M)}, L);
  auto tl = test::upload(DType::i32, {int64_t(K)}, l);
  auto out = test::arena().tensor(DType::f32, {int64_t(M), int64_t(K)});
  gpu::Recorder rec(test::ctx());
  ops::merge_similarity(rec, tF, tf, tB, tb, labels ? &tL : nullptr, labels ? &tl : nullptr, out);
  rec.run();
  auto want = reference(F, f, B, b, labels ? &L : nullptr, labels ? &l : nullptr, M, K, D);
  size_t positive = 0;
  for (double w : want) positive += w > 0;
  if (M * K > 20) EXPECT_GT(positive, 0u) << "the random boxes should overlap somewhere";
  test::expect_close(test::download<float>(out), want, 1e-6,
                     std::to_string(M) + "x" + std::to_string(K) + " D=" + std::to_string(D));
}

}  // namespace

TEST(KernelMergeSimilarity, MatchesReference) {
  run(37, 23, 256, false, 1);
  run(37, 23, 256, true, 2);
  run(5, 67, 13, false, 3);  // D not a multiple of 4
  run(1, 1, 4, true, 4);
  run(0, 9, 8, false, 5);
  run(9, 0, 8, false, 6);
}

TEST(KernelMergeSimilarity, IdenticalBoxesAndFeaturesGiveTheSquaredNorm) {
  // A box with itself has IoU 1; disjoint boxes give 0; negative dot products are clamped to 0.
  std::vector<float> F = {1, 0, 0, 0, 0, 2, 0, 0}, f = {1, 0, 0, 0, 0, -2, 0, 0};
  std::vector<float> B = {0, 0, 0, 1, 1, 1, 5, 5, 5, 6, 6, 6};
  auto tF = test::upload(DType::f32, {2, 4}, F), tf = test::upload(DType::f32, {2, 4}, f);
  auto tB = test::upload(DType::f32, {2, 6}, B);
  auto out = test::arena().tensor(DType::f32, {2, 2});
  gpu::Recorder rec(test::ctx());
  ops::merge_similarity(rec, tF, tf, tB, tB, nullptr, nullptr, out);
  rec.run();
  EXPECT_EQ(test::download<float>(out), (std::vector<float>{1.f, 0.f, 0.f, 0.f}));
}
