// Pooling, query decoder, merge head and post-processing vs the double-precision references of
// tests/ref/decoder_ref.h, with random weights in the official layout (tiny sizes) and random frames:
// M = 1, M not a multiple of the workgroup, superpoints of one point; BatchNorm and LayerNorm merge heads;
// matrix NMS against its matrix form; bad input gives clear errors.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "esam/model/merge_head.h"
#include "esam/model/pooling.h"
#include "esam/model/postprocess.h"
#include "esam/model/query_decoder.h"
#include "harness.h"
#include "kernel_expect.h"
#include "ref/decoder_ref.h"

using namespace esam;
using gpu::DType;

namespace {

std::vector<double> to_double(const std::vector<float>& v) { return {v.begin(), v.end()}; }

struct Frame {
  std::vector<float> feats, xyz;
  std::vector<int32_t> ids;
  int32_t M = 0;
};

// Points in a 4 m room, superpoints as spatially coherent blobs (ids by a coarse grid cell, then made
// contiguous), features U(−1, 1).
Frame random_frame(size_t N, int32_t M, int32_t C, uint64_t seed) {
  ref::SplitMix64 rng(seed);
  Frame f;
  f.M = M;
  std::vector<float> centres(size_t(M) * 3);
  for (auto& c : centres) c = float(rng.uniform(-2.0, 2.0));
  f.ids.resize(N);
  for (size_t j = 0; j < N; ++j) {
    const int32_t s = j < size_t(M) ? int32_t(j) : int32_t(rng.next() % uint64_t(M));
    f.ids[j] = s;
    for (int a = 0; a < 3; ++a) f.xyz.push_back(centres[size_t(s) * 3 + size_t(a)] + float(rng.uniform(-0.3, 0.3)));
  }
  for (size_t i = 0; i < N * size_t(C); ++i) f.feats.push_back(float(rng.uniform(-1.0, 1.0)));
  return f;
}

model::Weights make_weights(const model::ModelConfig& cfg, uint64_t seed) {
  return model::Weights::from_tensors(cfg, ref::random_decoder_tensors(cfg, seed));
}

struct Uploaded {
  gpu::Tensor feats, xyz, ids;
};
Uploaded upload(const Frame& f, int32_t C) {
  const int64_t N = int64_t(f.ids.size());
  return {test::upload(DType::f32, {N, C}, f.feats), test::upload(DType::f32, {N, 3}, f.xyz),
          test::upload(DType::i32, {N}, f.ids)};
}

}  // namespace

TEST(ModelDecoder, GeoPoolMatchesReference) {
  const auto cfg = ref::tiny_decoder_config();
  const auto w = make_weights(cfg, 1);
  for (auto [N, M] : {std::pair{1u, 1}, {300u, 1}, {257u, 67}, {40u, 40}}) {
    const Frame f = random_frame(N, M, cfg.point_dim(), N * 31 + uint64_t(M));
    model::check_superpoints(f.ids, f.M, "test");
    const auto u = upload(f, cfg.point_dim());
    gpu::Recorder rec(test::ctx());
    const auto r = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
    rec.run();
    const auto want = ref::geo_pool(w, f.feats, f.xyz, f.ids, f.M);
    const std::string what = "N=" + std::to_string(N) + " M=" + std::to_string(M);
    test::expect_close(test::download<float>(r.sp_xyz), want.sp_xyz, 1e-6, what + " sp_xyz");
    test::expect_close(test::download<float>(r.sp_feats), want.sp_feats, 1e-6, what + " sp_feats");
    test::expect_close(test::download<float>(r.weights), want.weights, 1e-6, what + " weights");
    // The order/start pair must describe the superpoints exactly.
    const auto order = test::download<int32_t>(r.point_order);
    const auto start = test::download<int32_t>(r.sp_start);
    for (int32_t s = 0; s < f.M; ++s)
      for (int32_t i = start[size_t(s)]; i < start[size_t(s) + 1]; ++i) EXPECT_EQ(f.ids[size_t(order[size_t(i)])], s);
    EXPECT_EQ(start.back(), int32_t(N));
  }
}

TEST(ModelDecoder, AveragePoolingIsThePlainMean) {
  auto cfg = ref::tiny_decoder_config();
  cfg.pooling = model::Pooling::average;
  const auto w = make_weights(cfg, 2);
  const Frame f = random_frame(257, 67, cfg.point_dim(), 5);
  const auto u = upload(f, cfg.point_dim());
  gpu::Recorder rec(test::ctx());
  const auto r = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
  rec.run();
  const size_t C = size_t(cfg.point_dim());
  std::vector<double> mean(size_t(f.M) * C, 0.0), count(size_t(f.M), 0.0);
  for (size_t j = 0; j < f.ids.size(); ++j) {
    count[size_t(f.ids[j])] += 1;
    for (size_t c = 0; c < C; ++c) mean[size_t(f.ids[j]) * C + c] += f.feats[j * C + c];
  }
  for (size_t i = 0; i < mean.size(); ++i) mean[i] /= count[i / C];
  test::expect_close(test::download<float>(r.sp_feats), mean, 1e-6, "average sp_feats");
  for (float v : test::download<float>(r.weights)) ASSERT_EQ(v, 1.0f);
  const auto want = ref::geo_pool(w, f.feats, f.xyz, f.ids, f.M);
  test::expect_close(test::download<float>(r.sp_xyz), want.sp_xyz, 1e-6, "average sp_xyz");
  // The config key round-trips and a wrong value is refused.
  EXPECT_EQ(model::ModelConfig::from_json(cfg.to_json()).pooling, model::Pooling::average);
  auto text = cfg.to_json();
  text.replace(text.find("\"average\""), 9, "\"median\"");
  test::expect_error([&] { model::ModelConfig::from_json(text); }, "pooling");
}

TEST(ModelDecoder, QueryDecoderMatchesReference) {
  // C = 18: point features that are not whole RGBA texels take the concat path of the point-mask input.
  // all_sp: superpoint-level masks at every level (the "small-sp" preset), so no point-level head at all.
  for (auto [N, M, heads, C, all_sp] : {std::tuple{150u, 1, 4, 16, false},
                                        {400u, 37, 4, 16, false},
                                        {300u, 70, 8, 16, false},
                                        {200u, 11, 4, 18, false},
                                        {300u, 41, 4, 16, true}}) {
    auto cfg = ref::tiny_decoder_config(C, 32, heads);
    if (all_sp) cfg.mask_pred_mode = {"SP", "SP", "SP", "SP"};
    const auto w = make_weights(cfg, 7 + uint64_t(M));
    const Frame f = random_frame(N, M, cfg.point_dim(), N + uint64_t(M) * 3);
    const auto u = upload(f, cfg.point_dim());
    gpu::Recorder rec(test::ctx());
    const auto pool = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
    const auto dec = model::query_decoder(rec, test::arena(), w, cfg, pool, u.feats, u.xyz);
    rec.run();
    // The reference decoder gets the device's pooled features (the pooling has its own test), so that the
    // two see the same superpoint features.
    const auto sp = to_double(test::download<float>(pool.sp_feats));
    const auto gw = to_double(test::download<float>(pool.weights));
    const auto want = ref::query_decoder(w, cfg, sp, gw, f.feats, f.xyz, f.ids, f.M);
    const std::string what =
        "N=" + std::to_string(N) + " M=" + std::to_string(M) + " C=" + std::to_string(C) + (all_sp ? " all SP" : "");
    if (all_sp) {
      EXPECT_FALSE(dec.point_hidden.view.valid()) << what << ": no point-level head, no point mask features";
      ASSERT_EQ(dec.mask_logits.back().shape, (gpu::Shape{M, M})) << what;
    }
    // Each output here is ~10-40 fp32 ops deep (projections, LayerNorms that divide by small deviations,
    // softmaxes, and mask logits that are cancelling 32-term dot products), so the single-op bound of 1e-6
    // is doubled: the worst case measured is 1.07e-6 (mask_logits_1, C = 18); a wrong operation gives > 1e-4.
    const double tol = 2e-6;
    ASSERT_EQ(dec.mask_logits.size(), want.mask_logits.size());
    for (size_t l = 0; l < want.mask_logits.size(); ++l)
      test::expect_close(test::download<float>(dec.mask_logits[l]), want.mask_logits[l], tol,
                         what + " mask_logits_" + std::to_string(l));
    test::expect_close(test::download<float>(dec.cls), want.cls, tol, what + " cls");
    test::expect_close(test::download<float>(dec.boxes), want.boxes, tol, what + " boxes");
    test::expect_close(test::download<float>(dec.sem), want.sem, tol, what + " sem");
    test::expect_close(test::download<float>(dec.queries), want.queries, tol, what + " queries");
  }
}

TEST(ModelDecoder, MergeHeadLayerAndBatchNorm) {
  for (auto norm : {model::MergeNorm::layer, model::MergeNorm::batch}) {
    const auto cfg = ref::tiny_decoder_config(16, 32, 4, 64, norm);
    const auto w = make_weights(cfg, 3);
    for (uint32_t K : {1u, 20u, 67u}) {
      auto q = test::random_floats(size_t(K) * 32, K, -2.f, 2.f);
      auto Q = test::upload(DType::f32, {K, 32}, q);
      gpu::Recorder rec(test::ctx());
      const auto f = model::merge_head(rec, test::arena(), w, Q);
      rec.run();
      test::expect_close(test::download<float>(f), ref::merge_head(w, to_double(q), K), 1e-6,
                         std::string(norm == model::MergeNorm::layer ? "LN" : "BN") + " K=" + std::to_string(K));
    }
  }
}

TEST(ModelDecoder, MatrixNmsMatchesMatrixForm) {
  ref::SplitMix64 rng(5);
  for (size_t K : {1u, 2u, 7u, 20u}) {
    for (int classes : {1, 3}) {
      // Soft masks over 50 points give consistent areas and intersections.
      const size_t N = 50;
      std::vector<double> p(K * N);
      for (auto& x : p) x = rng.uniform(0.0, 1.0) < 0.5 ? rng.uniform(0.0, 0.2) : rng.uniform(0.5, 1.0);
      std::vector<float> scores(K), areas(K, 0.f), inter(K * K, 0.f);
      std::vector<int32_t> labels(K);
      for (size_t a = 0; a < K; ++a) {
        scores[a] = float(rng.uniform(0.0, 1.0));
        labels[a] = int32_t(rng.next() % uint64_t(classes));
        for (size_t j = 0; j < N; ++j) areas[a] += float(p[a * N + j]);
        for (size_t b = 0; b < K; ++b)
          for (size_t j = 0; j < N; ++j) inter[a * K + b] += float(p[a * N + j] * p[b * N + j]);
      }
      const auto got = model::matrix_nms_linear(scores, labels, areas, inter);
      const auto want = ref::matrix_nms(to_double(scores), labels, to_double(areas), to_double(inter));
      ASSERT_EQ(got.order.size(), K);
      std::vector<int32_t> want_order;
      std::vector<double> want_scores;
      for (const auto& [i, s] : want) want_order.push_back(i), want_scores.push_back(s);
      test::expect_equal(got.order, want_order, "order K=" + std::to_string(K));
      test::expect_close(got.scores, want_scores, 1e-6, "scores K=" + std::to_string(K));
      for (size_t r = 1; r < K; ++r) EXPECT_GE(got.scores[r - 1], got.scores[r]);
    }
  }
}

TEST(ModelDecoder, PostprocessMatchesReference) {
  // Low thresholds so that several instances survive with random weights.
  // The last case is class-aware (3 classes): top-k over (query, class) pairs, NMS within a label.
  // all_sp: a superpoint-level last level, whose logits the reference gets broadcast to the points.
  for (auto [N, M, seed, classes, all_sp] : {std::tuple{600u, 30, 11u, 1, false},
                                             {500u, 1, 12u, 1, false},
                                             {700u, 45, 13u, 1, false},
                                             {400u, 17, 14u, 3, false},
                                             {600u, 33, 21u, 1, true}}) {
    auto cfg = ref::tiny_decoder_config();
    if (all_sp) cfg.mask_pred_mode = {"SP", "SP", "SP", "SP"};
    cfg.num_classes = classes;
    cfg.inst_score_thr = 0.05f;
    cfg.npoint_thr = 20;
    const auto w = make_weights(cfg, seed);
    const Frame f = random_frame(N, M, cfg.point_dim(), seed * 5);
    const auto u = upload(f, cfg.point_dim());
    gpu::Recorder rec(test::ctx());
    const auto pool = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
    const auto dec = model::query_decoder(rec, test::arena(), w, cfg, pool, u.feats, u.xyz);
    const auto got = model::postprocess(rec, w, cfg, dec, pool);
    // The reference post-processes the device's decoder outputs.
    std::vector<double> last = to_double(test::download<float>(dec.mask_logits.back()));
    if (all_sp) {  // [M, M] superpoint logits -> [M, N]: each point takes its superpoint's column
      std::vector<double> points(size_t(M) * N);
      for (size_t q = 0; q < size_t(M); ++q)
        for (size_t j = 0; j < N; ++j) points[q * N + j] = last[q * size_t(M) + size_t(f.ids[j])];
      last = std::move(points);
    }
    const auto want = ref::postprocess(
        w, cfg, to_double(test::download<float>(dec.cls)), last, to_double(test::download<float>(dec.boxes)),
        to_double(test::download<float>(pool.sp_xyz)), to_double(test::download<float>(dec.queries)), size_t(M), N);
    const std::string what = "N=" + std::to_string(N) + " M=" + std::to_string(M) +
                             " classes=" + std::to_string(classes) + (all_sp ? " all SP" : "");
    ASSERT_EQ(got.size(), want.size()) << what;
    EXPECT_EQ(got.num_points, int32_t(N));
    std::vector<double> ws, wb, wm;
    std::vector<uint8_t> wmask;
    std::vector<int32_t> wl;
    for (const auto& r : want) {
      ws.push_back(r.score);
      wb.insert(wb.end(), r.box.begin(), r.box.end());
      wm.insert(wm.end(), r.merge.begin(), r.merge.end());
      wmask.insert(wmask.end(), r.mask.begin(), r.mask.end());
      wl.push_back(r.label);
    }
    test::expect_equal(got.labels, wl, what + " labels");
    if (classes > 1) EXPECT_GT(*std::max_element(wl.begin(), wl.end()), 0) << what << ": expected several labels";
    test::expect_equal(got.masks, wmask, what + " masks");
    test::expect_close(got.scores, ws, 1e-6, what + " scores");
    test::expect_close(got.boxes, wb, 1e-6, what + " boxes");
    test::expect_close(got.merge_features, wm, 1e-6, what + " merge features");
    if (M > 1) EXPECT_GT(got.size(), 0u) << what << ": the test should keep some instances";

    if (all_sp) {  // every kept mask is a union of whole superpoints
      for (size_t i = 0; i < got.size(); ++i)
        for (size_t j = 0; j < N; ++j)
          ASSERT_EQ(got.masks[i * N + j],
                    got.masks[i * N + size_t(std::find(f.ids.begin(), f.ids.end(), f.ids[j]) - f.ids.begin())])
              << what << ": instance " << i << " splits a superpoint at point " << j;
      continue;  // the lean path below is the point-level head's
    }
    // Without the full last level, post-processing computes the kept rows itself: the same result, bit for bit.
    model::DecoderOptions lean;
    lean.last_level_logits = false;
    const auto dec2 = model::query_decoder(rec, test::arena(), w, cfg, pool, u.feats, u.xyz, lean);
    EXPECT_FALSE(dec2.mask_logits.back().view.valid());
    const auto got2 = model::postprocess(rec, w, cfg, dec2, pool);
    test::expect_equal(got2.masks, got.masks, what + " lean masks");
    test::expect_equal(got2.scores, got.scores, what + " lean scores");
    test::expect_equal(got2.merge_features, got.merge_features, what + " lean merge features");
  }
}

TEST(ModelDecoder, BadInputIsAClearError) {
  test::expect_error([] { model::check_superpoints({0, 1, 3}, 4, "frame 7"); }, "id 2");
  test::expect_error([] { model::check_superpoints({0, 5}, 2, "frame 7"); }, "outside [0, 2)");
  test::expect_error([] { model::check_superpoints({0}, 0, "frame 7"); }, "at least one superpoint");
  test::expect_error([] { model::check_superpoints({}, 1, "frame 7"); }, "at least one point");
  const auto cfg = ref::tiny_decoder_config();
  const auto w = make_weights(cfg, 1);
  const Frame f = random_frame(20, 3, cfg.point_dim(), 1);
  const auto u = upload(f, cfg.point_dim());
  auto wrong = test::arena().tensor(DType::f32, {20, 5});
  gpu::Recorder rec(test::ctx());
  test::expect_error([&] { model::geo_pool(rec, test::arena(), w, wrong, u.xyz, u.ids, 3); }, "point_feats");
  test::expect_error([&] { model::geo_pool(rec, test::arena(), w, u.feats, wrong, u.ids, 3); }, "xyz");
  auto missing = w.tensors();
  missing.erase("decoder.out_norm.weight");
  const auto w2 = model::Weights::from_tensors(cfg, missing);
  const auto pool = model::geo_pool(rec, test::arena(), w2, u.feats, u.xyz, u.ids, 3);
  test::expect_error([&] { model::query_decoder(rec, test::arena(), w2, cfg, pool, u.feats, u.xyz); },
                     "decoder.out_norm.weight");
  rec.run();
}

TEST(ModelDecoder, BitIdenticalRunToRun) {
  auto cfg = ref::tiny_decoder_config();
  cfg.inst_score_thr = 0.05f;
  cfg.npoint_thr = 20;
  const auto w = make_weights(cfg, 21);
  const Frame f = random_frame(500, 23, cfg.point_dim(), 21);
  auto run = [&] {
    const auto u = upload(f, cfg.point_dim());
    gpu::Recorder rec(test::ctx());
    const auto pool = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
    const auto dec = model::query_decoder(rec, test::arena(), w, cfg, pool, u.feats, u.xyz);
    auto inst = model::postprocess(rec, w, cfg, dec, pool);
    std::vector<float> all = test::download<float>(pool.sp_feats);
    for (const auto& t : {dec.mask_logits.back(), dec.cls, dec.boxes, dec.queries}) {
      const auto v = test::download<float>(t);
      all.insert(all.end(), v.begin(), v.end());
    }
    all.insert(all.end(), inst.scores.begin(), inst.scores.end());
    all.insert(all.end(), inst.merge_features.begin(), inst.merge_features.end());
    return std::pair{all, inst.masks};
  };
  const auto a = run(), b = run();
  test::expect_equal(a.first, b.first, "features");
  test::expect_equal(a.second, b.second, "masks");
}

TEST(ModelDecoder, NonFiniteScoresKeepNothing) {
  // NaN class logits (e.g. from non-finite features) must give a defined, empty result, not garbage.
  auto cfg = ref::tiny_decoder_config();
  cfg.inst_score_thr = 0.0f;
  cfg.npoint_thr = 0;
  auto tensors = ref::random_decoder_tensors(cfg, 5);
  for (auto& v : tensors["decoder.out_cls.2.bias"].data) v = NAN;
  const auto w = model::Weights::from_tensors(cfg, tensors);
  const Frame f = random_frame(300, 25, cfg.point_dim(), 5);
  const auto u = upload(f, cfg.point_dim());
  gpu::Recorder rec(test::ctx());
  const auto pool = model::geo_pool(rec, test::arena(), w, u.feats, u.xyz, u.ids, f.M);
  const auto dec = model::query_decoder(rec, test::arena(), w, cfg, pool, u.feats, u.xyz);
  const auto inst = model::postprocess(rec, w, cfg, dec, pool);
  EXPECT_EQ(inst.size(), 0u);
  EXPECT_EQ(inst.masks.size(), 0u);
}
