// The decoder's own kernels vs the naive references of tests/ref/decoder_ref.h on random inputs: attention
// masks (fully blocked rows), the docs/inference.md §5.4 mask pooling (M = 1, single-point superpoints), masked
// multi-head attention (Q not a multiple of the workgroup, fully blocked rows, packed q|k|v views), top-k by rank
// with ties, the instance-mask statistics and the row L2 normalisation.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "harness.h"
#include "kernel_expect.h"
#include "model/decoder_kernels.h"
#include "ref/decoder_ref.h"

using namespace esam;
using gpu::DType;
namespace k = esam::model::kernels;

namespace {

std::vector<double> to_double(const std::vector<float>& v) { return {v.begin(), v.end()}; }

template <class T>
std::vector<uint8_t> to_u8(const std::vector<T>& v) {
  return std::vector<uint8_t>(v.begin(), v.end());
}

// Random contiguous superpoint ids: every id 0..M-1 used at least once, the rest random.
std::vector<int32_t> random_ids(size_t N, int32_t M, uint64_t seed) {
  ref::SplitMix64 rng(seed);
  std::vector<int32_t> ids(N);
  for (size_t j = 0; j < N; ++j) ids[j] = j < size_t(M) ? int32_t(j) : int32_t(rng.next() % uint64_t(M));
  for (size_t j = N - 1; j > 0; --j) std::swap(ids[j], ids[rng.next() % (j + 1)]);
  return ids;
}

}  // namespace

TEST(ModelDecoderKernels, AttentionBlockMaskUnblocksFullRows) {
  for (auto [R, C] : {std::pair{1u, 1u}, {7u, 13u}, {67u, 61u}, {3u, 2000u}}) {
    auto x = test::random_floats(size_t(R) * C, 11 + R * C, -1.f, 1.f);
    for (uint32_t c = 0; c < C; ++c) x[c] = -std::abs(x[c]) - 1e-3f;  // row 0 fully blocked
    auto X = test::upload(DType::f32, {R, C}, x);
    auto B = test::arena().tensor(DType::u32, {R, C});
    gpu::Recorder rec(test::ctx());
    k::attention_block_mask(rec, X, B);
    rec.run();
    const auto want = ref::block_mask(to_double(x), R, C);
    test::expect_equal(to_u8(test::download<uint32_t>(B)), want, "R=" + std::to_string(R) + " C=" + std::to_string(C));
    EXPECT_EQ(std::accumulate(want.begin(), want.begin() + C, 0), 0);
  }
}

TEST(ModelDecoderKernels, SuperpointColumnsBroadcastToPoints) {
  // (Q, M, N): one superpoint; one point per superpoint; Q * N not a multiple of the workgroup.
  for (auto [Q, M, N] : {std::tuple{3u, 1u, 50u}, {6u, 6u, 6u}, {21u, 37u, 1003u}}) {
    const auto ids = random_ids(N, int32_t(M), Q * 7 + M + N);
    const auto x = test::random_floats(size_t(Q) * M, 9 + Q + M, -3.f, 3.f);
    auto X = test::upload(DType::f32, {Q, M}, x);
    auto S = test::upload(DType::i32, {N}, ids);
    auto O = test::arena().tensor(DType::f32, {Q, N});
    gpu::Recorder rec(test::ctx());
    k::superpoint_columns(rec, X, S, O);
    rec.run();
    std::vector<float> want(size_t(Q) * N);
    for (uint32_t q = 0; q < Q; ++q)
      for (uint32_t j = 0; j < N; ++j) want[size_t(q) * N + j] = x[size_t(q) * M + size_t(ids[j])];
    test::expect_equal(test::download<float>(O), want,
                       "Q=" + std::to_string(Q) + " M=" + std::to_string(M) + " N=" + std::to_string(N));
  }
  gpu::Recorder rec(test::ctx());
  auto X = test::arena().tensor(DType::f32, {2, 3});
  auto S = test::arena().tensor(DType::i32, {5});
  EXPECT_THROW(k::superpoint_columns(rec, X, S, test::arena().tensor(DType::f32, {2, 4})), Error);
  EXPECT_THROW(
      k::superpoint_columns(rec, X, test::arena().tensor(DType::f32, {5}), test::arena().tensor(DType::f32, {2, 5})),
      Error);
}

TEST(ModelDecoderKernels, PoolBlockMask) {
  // (Q, N, M): one superpoint; single-point superpoints; Q not a multiple of the workgroup.
  for (auto [Q, N, M] : {std::tuple{5u, 40u, 1u}, {9u, 9u, 9u}, {67u, 500u, 37u}}) {
    const auto ids = random_ids(N, int32_t(M), Q + N + M);
    auto wv = test::random_floats(N, 3 + N, 0.01f, 1.99f);
    auto logits = test::random_floats(size_t(Q) * N, 5 + Q, -2.f, 2.f);
    for (uint32_t j = 0; j < N; ++j) logits[j] = -0.1f - std::abs(logits[j]);  // row 0: every point blocked
    // Row 1 blocked exactly on superpoint 0: its score is the w-mean there, 0 elsewhere.
    for (uint32_t j = 0; j < N && Q > 1; ++j) logits[N + j] = ids[j] == 0 ? -1.f : 1.f;
    std::vector<float> row_max(Q);
    for (uint32_t q = 0; q < Q; ++q)
      row_max[q] = *std::max_element(logits.begin() + q * N, logits.begin() + (q + 1) * N);
    std::vector<int32_t> order(N), start(M + 1);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return ids[size_t(a)] < ids[size_t(b)]; });
    for (uint32_t s = 0, i = 0; s <= M; ++s) {
      while (i < N && uint32_t(ids[size_t(order[i])]) < s) ++i;
      start[s] = int32_t(i);
    }
    auto L = test::upload(DType::f32, {Q, N}, logits);
    auto RM = test::upload(DType::f32, {Q}, row_max);
    auto W = test::upload(DType::f32, {N}, wv);
    auto O = test::upload(DType::i32, {N}, order);
    auto S = test::upload(DType::i32, {M + 1}, start);
    auto score = test::arena().tensor(DType::f32, {Q, M});
    auto blocked = test::arena().tensor(DType::u32, {Q, M});
    gpu::Recorder rec(test::ctx());
    k::pool_block_score(rec, L, RM, W, O, S, score);
    k::pool_block_mask(rec, score, blocked);
    rec.run();
    const std::string what = "Q=" + std::to_string(Q) + " N=" + std::to_string(N) + " M=" + std::to_string(M);
    const auto want_score =
        ref::pool_block_score(ref::block_mask(to_double(logits), Q, N), Q, N, to_double(wv), ids, M);
    test::expect_close(test::download<float>(score), want_score, 1e-6, what);
    // The mask from the kernel's own scores (thresholds on fp32 sums), and checked against the double one.
    const auto got = to_u8(test::download<uint32_t>(blocked));
    test::expect_equal(got, ref::pool_block_mask(want_score, Q, M), what);
    for (uint32_t q = 0; q < Q; ++q)  // never a fully blocked row
      EXPECT_LT(std::accumulate(got.begin() + q * M, got.begin() + (q + 1) * M, 0u), M) << what;
  }
}

TEST(ModelDecoderKernels, SegmentStarts) {
  for (auto [N, M] : {std::pair{1u, 1u}, {50u, 1u}, {300u, 41u}}) {
    auto ids = random_ids(N, int32_t(M), N);
    std::vector<uint32_t> sorted(ids.begin(), ids.end());
    std::sort(sorted.begin(), sorted.end());
    std::vector<int32_t> want(M + 1);
    for (uint32_t s = 0; s <= M; ++s)
      want[s] = int32_t(std::lower_bound(sorted.begin(), sorted.end(), s) - sorted.begin());
    auto S = test::upload(DType::u32, {N}, sorted);
    auto out = test::arena().tensor(DType::i32, {M + 1});
    gpu::Recorder rec(test::ctx());
    k::segment_starts(rec, S, M, out);
    rec.run();
    test::expect_equal(test::download<int32_t>(out), want);
  }
}

TEST(ModelDecoderKernels, MaskedAttention) {
  for (uint32_t qb : {1u, 2u, 3u, 4u}) {
    struct Case {
      uint32_t rows, keys, heads, hd;
      bool mask, packed;
    };
    for (const Case c :
         {Case{1, 1, 1, 4, true, false}, Case{7, 5, 4, 8, true, false}, Case{67, 130, 8, 32, true, false},
          Case{33, 33, 4, 8, false, true}, Case{65, 1, 2, 16, false, false}, Case{17, 17, 1, 64, true, true}}) {
      if (qb != 4 && c.hd != 8) continue;  // the other blockings on the hd = 8 cases only (fewer pipelines to JIT)
      const uint32_t D = c.heads * c.hd, R = c.rows, K = c.keys;
      const std::string what = "rows=" + std::to_string(R) + " keys=" + std::to_string(K) +
                               " heads=" + std::to_string(c.heads) + " hd=" + std::to_string(c.hd) +
                               " qb=" + std::to_string(qb);
      auto q = test::random_floats(size_t(R) * D, R * 7 + D, -1.5f, 1.5f);
      auto kk = test::random_floats(size_t(K) * D, K * 5 + D, -1.5f, 1.5f);
      auto v = test::random_floats(size_t(K) * D, K * 3 + D, -1.f, 1.f);
      std::vector<uint32_t> mask;
      if (c.mask) {
        mask = test::random_uints(size_t(R) * K, R + K, 0, 1);
        std::fill(mask.begin(), mask.begin() + K, 1u);  // row 0 fully blocked → zeros
      }
      gpu::Recorder rec(test::ctx());
      auto out = test::arena().tensor(DType::f32, {R, D});
      gpu::Tensor Mt = c.mask ? test::upload(DType::u32, {R, K}, mask) : gpu::Tensor{};
      gpu::Tensor packed, Q, Kt, V;
      if (c.packed) {  // self-attention layout: one [rows, 3D] tensor holding q | k | v
        ASSERT_EQ(R, K);
        std::vector<float> p(size_t(R) * 3 * D);
        for (uint32_t r = 0; r < R; ++r)
          for (uint32_t e = 0; e < D; ++e) {
            p[r * 3 * D + e] = q[r * D + e];
            p[r * 3 * D + D + e] = kk[r * D + e];
            p[r * 3 * D + 2 * D + e] = v[r * D + e];
          }
        packed = test::upload(DType::f32, {R, 3 * D}, p);
        k::masked_attention(rec, {&packed, 0, 3 * D}, {&packed, D, 3 * D}, {&packed, 2 * D, 3 * D}, R, K, c.heads, c.hd,
                            c.mask ? &Mt : nullptr, out, qb);
      } else {
        Q = test::upload(DType::f32, {R, D}, q);
        Kt = test::upload(DType::f32, {K, D}, kk);
        V = test::upload(DType::f32, {K, D}, v);
        k::masked_attention(rec, {&Q, 0, D}, {&Kt, 0, D}, {&V, 0, D}, R, K, c.heads, c.hd, c.mask ? &Mt : nullptr, out,
                            qb);
      }
      rec.run();
      const auto m8 = to_u8(mask);
      const auto want =
          ref::attention_core(to_double(q), to_double(kk), to_double(v), R, K, c.heads, c.hd, c.mask ? &m8 : nullptr);
      const auto got = test::download<float>(out);
      test::expect_close(got, want, 1e-6, what);
      if (c.mask)
        for (uint32_t e = 0; e < D; ++e) EXPECT_EQ(got[e], 0.f) << what << ": fully blocked row must be zero";
    }
  }
}

TEST(ModelDecoderKernels, MaskedAttentionRejectsBadViews) {
  auto t = test::arena().tensor(DType::f32, {4, 8});
  auto out = test::arena().tensor(DType::f32, {4, 8});
  gpu::Recorder rec(test::ctx());
  test::expect_error(
      [&] {
        k::masked_attention(rec, {&t, 0, 8}, {&t, 0, 8}, {&t, 0, 8}, 4, 4, 4, 2, nullptr, out);
      },
      "head dim");
  test::expect_error(
      [&] {
        k::masked_attention(rec, {&t, 0, 8}, {&t, 0, 8}, {&t, 0, 8}, 4, 5, 2, 4, nullptr, out);
      },
      "too small");
}

TEST(ModelDecoderKernels, TopkRankWithTies) {
  for (auto [Q, C, classes, kk] :
       {std::tuple{1u, 2u, 1u, 1u}, {37u, 2u, 1u, 20u}, {70u, 19u, 18u, 20u}, {5u, 2u, 1u, 5u}}) {
    auto p = test::random_floats(size_t(Q) * C, Q * C, 0.f, 1.f);
    for (uint32_t i = 0; i + 3 < Q * C; i += 4) p[i + 3] = p[i];  // exact ties
    if (Q * C > 6) p[5] = NAN;                                    // ranks as −∞
    auto P = test::upload(DType::f32, {Q, C}, p);
    auto pair = test::arena().tensor(DType::i32, {kk}), query = test::arena().tensor(DType::i32, {kk});
    auto score = test::arena().tensor(DType::f32, {kk});
    gpu::Recorder rec(test::ctx());
    k::topk_rank(rec, P, classes, kk, pair, query, score);
    rec.run();
    std::vector<int32_t> idx(Q * classes);
    std::iota(idx.begin(), idx.end(), 0);
    auto sc = [&](int32_t i) {
      const float v = p[size_t(i / classes) * C + size_t(i % classes)];
      return std::isnan(v) ? -INFINITY : v;
    };
    std::stable_sort(idx.begin(), idx.end(), [&](int32_t a, int32_t b) { return sc(a) > sc(b); });
    idx.resize(kk);
    std::vector<int32_t> want_q;
    std::vector<float> want_s;
    for (int32_t i : idx) want_q.push_back(i / int32_t(classes)), want_s.push_back(sc(i));
    test::expect_equal(test::download<int32_t>(pair), idx, "pair");
    test::expect_equal(test::download<int32_t>(query), want_q, "query");
    test::expect_equal(test::download<float>(score), want_s, "score");
  }
}

TEST(ModelDecoderKernels, InstanceMaskStats) {
  for (auto [K, N] : {std::pair{1u, 1u}, {20u, 3001u}, {3u, 130u}}) {
    auto l = test::random_floats(size_t(K) * N, K + N, -3.f, 3.f);
    auto L = test::upload(DType::f32, {K, N}, l);
    auto prob = test::arena().tensor(DType::f32, {K, N});
    auto bin = test::arena().tensor(DType::u32, {K, N});
    auto stats = test::arena().tensor(DType::f32, {K, 4});
    gpu::Recorder rec(test::ctx());
    k::instance_mask_stats(rec, L, 0.4f, prob, bin, stats);
    rec.run();
    std::vector<double> want_p(l.size()), want_s(size_t(K) * 4, 0.0);
    std::vector<uint8_t> want_b(l.size());
    for (size_t r = 0; r < K; ++r)
      for (size_t j = 0; j < N; ++j) {
        const double x = l[r * N + j], pj = 1.0 / (1.0 + std::exp(-x));
        want_p[r * N + j] = pj;
        want_b[r * N + j] = pj > double(0.4f);
        if (x > 0) want_s[4 * r] += pj, want_s[4 * r + 1] += 1;
        want_s[4 * r + 2] += pj;
        want_s[4 * r + 3] += want_b[r * N + j];
      }
    test::expect_close(test::download<float>(prob), want_p, 1e-6, "prob");
    test::expect_equal(to_u8(test::download<uint32_t>(bin)), want_b, "binary");
    test::expect_close(test::download<float>(stats), want_s, 1e-6, "stats");
  }
}

TEST(ModelDecoderKernels, L2NormalizeRows) {
  auto x = test::random_floats(7 * 33, 9, -2.f, 2.f);
  std::fill(x.begin(), x.begin() + 33, 0.f);  // a zero row stays zero (eps)
  auto X = test::upload(DType::f32, {7, 33}, x);
  auto Y = test::arena().tensor(DType::f32, {7, 33});
  gpu::Recorder rec(test::ctx());
  k::l2_normalize_rows(rec, X, Y);
  rec.run();
  std::vector<double> want(x.size());
  for (size_t r = 0; r < 7; ++r) {
    double ss = 0;
    for (size_t c = 0; c < 33; ++c) ss += double(x[r * 33 + c]) * x[r * 33 + c];
    for (size_t c = 0; c < 33; ++c) want[r * 33 + c] = x[r * 33 + c] / std::max(std::sqrt(ss), 1e-12);
  }
  test::expect_close(test::download<float>(Y), want);
}

TEST(ModelDecoderKernels, PointMaskInputPadsCoordinates) {
  for (auto [N, C] : {std::pair{1u, 4u}, {67u, 16u}, {130u, 96u}}) {
    auto xyz = test::random_floats(size_t(N) * 3, N, -3.f, 3.f);
    auto f = test::random_floats(size_t(N) * C, N + C);
    auto X = test::upload(DType::f32, {N, 3}, xyz);
    auto F = test::upload(DType::f32, {N, C}, f);
    auto out = test::arena().tensor(DType::f32, {N, C + 4});
    gpu::Recorder rec(test::ctx());
    k::point_mask_input(rec, X, F, out);
    rec.run();
    std::vector<float> want;
    for (size_t j = 0; j < N; ++j) {
      want.insert(want.end(), {xyz[3 * j], xyz[3 * j + 1], xyz[3 * j + 2], 0.f});
      want.insert(want.end(), f.begin() + long(j * C), f.begin() + long((j + 1) * C));
    }
    test::expect_equal(test::download<float>(out), want);
  }
  auto bad = test::arena().tensor(DType::f32, {2, 6});
  auto X = test::arena().tensor(DType::f32, {2, 3});
  auto out = test::arena().tensor(DType::f32, {2, 10});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { k::point_mask_input(rec, X, bad, out); }, "multiple of 4");
}

TEST(ModelDecoderKernels, SoftIntersectionsCompensated) {
  for (auto [K, N] : {std::pair{1u, 1u}, {20u, 20000u}, {7u, 1001u}}) {  // both paths, a long row
    auto p = test::random_floats(size_t(K) * N, K * N, 0.f, 1.f);
    auto P = test::upload(DType::f32, {K, N}, p);
    auto I = test::arena().tensor(DType::f32, {K, K});
    gpu::Recorder rec(test::ctx());
    k::soft_intersections(rec, P, I);
    rec.run();
    std::vector<double> want(size_t(K) * K, 0.0);
    for (size_t a = 0; a < K; ++a)
      for (size_t b = 0; b < K; ++b)
        for (size_t j = 0; j < N; ++j) want[a * K + b] += double(p[a * N + j]) * p[b * N + j];
    // Compensated: close to the exactly rounded sums, far below a plain fp32 sum's drift.
    test::expect_close(test::download<float>(I), want, 1e-7, "K=" + std::to_string(K) + " N=" + std::to_string(N));
  }
}
