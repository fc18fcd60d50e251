// The online merger (docs/inference.md §7.2–7.5) on hand-built cases and against a brute-force reference of the
// whole per-frame step on random frames.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include "harness.h"
#include "kernel_expect.h"
#include "merge/online_merger.h"
#include "merge/voxel_map.h"
#include "test_session_scene.h"

using namespace esam;
using merge::MergeRule;

namespace {

using SplitMix = esam::test::SplitMix64;  // tests/test_rng.h

// A frame of K instances over N points; instance k covers points [k·N/K, (k+1)·N/K).
struct FrameBuilder {
  model::FrameInstances fi;
  explicit FrameBuilder(int32_t n, int32_t dim) {
    fi.num_points = n;
    fi.merge_dim = dim;
  }
  FrameBuilder& add(float score, std::array<float, 6> box, std::vector<float> feature, std::vector<uint32_t> points) {
    std::vector<uint8_t> mask(size_t(fi.num_points), 0);
    for (auto p : points) mask[p] = 1;
    fi.masks.insert(fi.masks.end(), mask.begin(), mask.end());
    fi.scores.push_back(score);
    fi.labels.push_back(0);
    fi.boxes.insert(fi.boxes.end(), box.begin(), box.end());
    feature.resize(size_t(fi.merge_dim));
    fi.merge_features.insert(fi.merge_features.end(), feature.begin(), feature.end());
    return *this;
  }
};

std::vector<float> unit(std::vector<float> v) {
  double n = 0;
  for (float x : v) n += double(x) * x;
  for (auto& x : v) x = float(x / std::sqrt(n));
  return v;
}

std::vector<uint32_t> iota(uint32_t from, uint32_t to) {
  std::vector<uint32_t> v(to - from);
  std::iota(v.begin(), v.end(), from);
  return v;
}

std::vector<uint32_t> identity_voxels(size_t n, uint32_t base = 0) { return iota(base, base + uint32_t(n)); }

merge::OnlineMerger learned_merger(size_t cap = 100, bool use_box = true, bool use_feature = true) {
  merge::MergerOptions o;
  o.rule = MergeRule::learned;
  o.view_cap = cap;
  o.use_box = use_box;
  o.use_feature = use_feature;
  return merge::OnlineMerger(o, &test::ctx());
}

}  // namespace

TEST(MergeOnline, SameObjectInTwoFramesIsOneInstance) {
  auto m = learned_merger();
  const auto f = unit({1, 2, 3, 4});
  FrameBuilder a(10, 4), b(10, 4);
  a.add(0.8f, {0, 0, 0, 1, 1, 1}, f, iota(0, 6));
  b.add(0.6f, {0.1f, 0, 0, 1.1f, 1, 1}, f, iota(2, 10));
  m.merge(a.fi, identity_voxels(10), 0);
  auto s = m.merge(b.fi, identity_voxels(10, 4), 1);  // the second frame's points fall on voxels 4..13
  EXPECT_EQ(s.matched, 1u);
  EXPECT_EQ(s.added, 0u);
  ASSERT_EQ(m.instances().size(), 1u);
  const auto& inst = m.instances()[0];
  EXPECT_EQ(inst.voxels, iota(0, 14));  // union of voxels 0..5 and 6..13
  EXPECT_EQ(inst.count, 1u);
  EXPECT_EQ(inst.first_frame, 0u);
  EXPECT_EQ(inst.last_frame, 1u);
  EXPECT_FLOAT_EQ(inst.score, 0.7f);
  EXPECT_FLOAT_EQ(inst.box[0], 0.05f);
}

TEST(MergeOnline, IdenticalObjectsFarApartStayTwo) {
  auto m = learned_merger();
  const auto f = unit({1, -1, 0.5f, 2});
  FrameBuilder a(10, 4), b(10, 4);
  a.add(0.9f, {0, 0, 0, 1, 1, 1}, f, iota(0, 10));
  b.add(0.9f, {5, 0, 0, 6, 1, 1}, f, iota(0, 10));  // same feature, disjoint box: IoU 0 → C = 0
  m.merge(a.fi, identity_voxels(10), 0);
  auto s = m.merge(b.fi, identity_voxels(10, 100), 1);
  EXPECT_EQ(s.matched, 0u);
  EXPECT_EQ(s.added, 1u);
  EXPECT_EQ(m.instances().size(), 2u);
}

TEST(MergeOnline, OppositeFeaturesDoNotMerge) {
  auto m = learned_merger();
  FrameBuilder a(4, 2), b(4, 2);
  a.add(0.9f, {0, 0, 0, 1, 1, 1}, {1, 0}, iota(0, 4));
  b.add(0.9f, {0, 0, 0, 1, 1, 1}, {-1, 0}, iota(0, 4));  // dot −1 → C clamped to 0 → not kept
  m.merge(a.fi, identity_voxels(4), 0);
  EXPECT_EQ(m.merge(b.fi, identity_voxels(4), 1).added, 1u);
}

TEST(MergeOnline, AblationsDropOneFactor) {
  // Same features, disjoint boxes: only the box-free rule merges. Same box, opposite features: only the
  // feature-free rule merges.
  const auto f = unit({1, -1, 0.5f, 2});
  FrameBuilder a(10, 4), far(10, 4), opposite(10, 4);
  a.add(0.9f, {0, 0, 0, 1, 1, 1}, f, iota(0, 10));
  far.add(0.9f, {5, 0, 0, 6, 1, 1}, f, iota(0, 10));
  opposite.add(0.9f, {0, 0, 0, 1, 1, 1}, {-f[0], -f[1], -f[2], -f[3]}, iota(0, 10));
  for (auto [use_box, use_feature, far_merges, opposite_merges] :
       {std::tuple{true, true, false, false}, {false, true, true, false}, {true, false, false, true}}) {
    auto m1 = learned_merger(100, use_box, use_feature), m2 = learned_merger(100, use_box, use_feature);
    m1.merge(a.fi, identity_voxels(10), 0);
    m2.merge(a.fi, identity_voxels(10), 0);
    EXPECT_EQ(m1.merge(far.fi, identity_voxels(10, 100), 1).matched, far_merges ? 1u : 0u) << use_box << use_feature;
    EXPECT_EQ(m2.merge(opposite.fi, identity_voxels(10), 1).matched, opposite_merges ? 1u : 0u)
        << use_box << use_feature;
  }
}

TEST(MergeOnline, RunningMeansAreExact) {
  auto m = learned_merger();
  const std::vector<float> scores = {0.9f, 0.3f, 0.61f, 0.47f};
  std::vector<std::vector<float>> feats;
  for (int t = 0; t < 4; ++t) feats.push_back(unit({1.f, 0.1f * float(t), 0.2f, -0.05f * float(t)}));
  for (int t = 0; t < 4; ++t) {
    FrameBuilder fb(8, 4);
    const float d = 0.01f * float(t);
    fb.add(scores[size_t(t)], {d, 0, 0, 1 + d, 1 + 2 * d, 1}, feats[size_t(t)], iota(0, 8));
    auto s = m.merge(fb.fi, identity_voxels(8), uint32_t(t));
    EXPECT_EQ(s.matched, t == 0 ? 0u : 1u);
  }
  ASSERT_EQ(m.instances().size(), 1u);
  const auto& inst = m.instances()[0];
  EXPECT_EQ(inst.count, 3u);
  // The recurrence with the incremented count, replayed in float32, must be bit-identical...
  float want_score = scores[0];
  std::vector<float> want_f = feats[0];
  for (uint32_t t = 1; t < 4; ++t) {
    want_score = merge::running_mean(want_score, scores[t], t);
    for (size_t d = 0; d < 4; ++d) want_f[d] = merge::running_mean(want_f[d], feats[t][d], t);
  }
  EXPECT_EQ(inst.score, want_score);
  test::expect_equal(inst.feature, want_f, "feature");
  // ...and equal to the plain mean of all observations (not re-normalised).
  EXPECT_NEAR(inst.score, (0.9 + 0.3 + 0.61 + 0.47) / 4, 1e-6);
  for (size_t d = 0; d < 4; ++d) {
    double mean = 0;
    for (auto& f : feats) mean += f[d] / 4.0;
    EXPECT_NEAR(inst.feature[d], mean, 1e-6);
  }
  EXPECT_NEAR(inst.box[0], (0.0 + 0.01 + 0.02 + 0.03) / 4, 1e-6);
  EXPECT_NEAR(inst.box[4], 1 + 2 * (0.0 + 0.01 + 0.02 + 0.03) / 4, 1e-6);
}

TEST(MergeOnline, FewerStoredThanNewPadsAndRegistersTheRest) {
  auto m = learned_merger();
  FrameBuilder a(12, 3), b(12, 3);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, unit({1, 0, 0}), iota(0, 4));
  // Three new instances: the middle one matches the stored one best.
  b.add(0.4f, {0.5f, 0, 0, 1.5f, 1, 1}, unit({1, 0.2f, 0}), iota(0, 4))
      .add(0.4f, {0, 0, 0, 1, 1, 1}, unit({1, 0, 0}), iota(4, 8))
      .add(0.4f, {0, 0, 0, 1, 1, 1}, unit({0, 1, 0}), iota(8, 12));
  m.merge(a.fi, identity_voxels(12), 0);
  auto s = m.merge(b.fi, identity_voxels(12, 20), 1);
  EXPECT_EQ(s.matched, 1u);
  EXPECT_EQ(s.added, 2u);
  ASSERT_EQ(m.instances().size(), 3u);
  EXPECT_EQ(m.instances()[0].voxels.size(), 8u);  // 0..3 plus the matched one's 24..27
  EXPECT_EQ(m.instances()[0].voxels.back(), 27u);
  EXPECT_EQ(m.instances()[1].first_frame, 1u);  // registered in frame order of the new instances
  EXPECT_EQ(m.instances()[1].voxels.front(), 20u);
}

TEST(MergeOnline, EmptyFrames) {
  auto m = learned_merger();
  FrameBuilder empty(16, 4), one(16, 4);
  one.add(0.5f, {0, 0, 0, 1, 1, 1}, unit({1, 1, 1, 1}), iota(3, 9));
  EXPECT_EQ(m.merge(empty.fi, identity_voxels(16), 0).total, 0u);  // first frame without instances
  EXPECT_EQ(m.merge(one.fi, identity_voxels(16), 1).added, 1u);
  auto s = m.merge(empty.fi, identity_voxels(16), 2);
  EXPECT_EQ(s.total, 1u);
  EXPECT_EQ(s.matched + s.added, 0u);
  EXPECT_EQ(m.merge(one.fi, identity_voxels(16), 3).matched, 1u);
  EXPECT_EQ(m.instances()[0].last_frame, 3u);
  EXPECT_EQ(m.frames_merged(), 4u);
}

TEST(MergeOnline, ViewIsStorageOrderUpToTheCapThenBestByScore) {
  auto m = learned_merger(3);
  FrameBuilder a(6, 2);
  const float s[] = {0.2f, 0.9f, 0.5f};
  for (int k = 0; k < 3; ++k) a.add(s[k], {float(10 * k), 0, 0, float(10 * k + 1), 1, 1}, {1, 0}, {uint32_t(k)});
  m.merge(a.fi, identity_voxels(6), 0);
  EXPECT_EQ(m.view(), (std::vector<uint32_t>{0, 1, 2}));  // ≤ cap: storage order, not sorted
  FrameBuilder b(6, 2);
  b.add(0.7f, {100, 0, 0, 101, 1, 1}, {1, 0}, {5}).add(0.1f, {200, 0, 0, 201, 1, 1}, {1, 0}, {4});
  m.merge(b.fi, identity_voxels(6), 1);
  EXPECT_EQ(m.instances().size(), 5u);
  EXPECT_EQ(m.view(), (std::vector<uint32_t>{1, 3, 2}));  // > cap: the 3 best, descending
}

TEST(MergeOnline, ScoreSupportRanksConfirmedInstancesFirst) {
  // Instance 0 (score 0.6) is seen in three frames, instance 1 (0.9) once. ESAM's score ranks 1 first;
  // with score_support 2 the reported scores are 0.6·3/5 = 0.36 and 0.9·1/3 = 0.3, so 0 comes first.
  for (double support : {0.0, 2.0}) {
    merge::MergerOptions o;
    o.rule = MergeRule::learned;
    o.view_cap = 1;
    o.score_support = support;
    merge::OnlineMerger m(o, &test::ctx());
    const auto f = unit({1, 0}), g = unit({0, 1});
    for (uint32_t frame = 0; frame < 3; ++frame) {
      FrameBuilder b(4, 2);
      b.add(0.6f, {0, 0, 0, 1, 1, 1}, f, {0, 1});
      if (frame == 2) b.add(0.9f, {5, 0, 0, 6, 1, 1}, g, {2, 3});
      m.merge(b.fi, identity_voxels(4), frame);
    }
    ASSERT_EQ(m.instances().size(), 2u);
    EXPECT_EQ(m.instances()[0].count, 2u);
    EXPECT_FLOAT_EQ(m.instances()[0].score, 0.6f);  // the running mean itself is unchanged
    if (support == 0) {
      EXPECT_EQ(m.reported_score(m.instances()[0]), m.instances()[0].score);  // ESAM's score, bit for bit
      EXPECT_EQ(m.view(), (std::vector<uint32_t>{1}));
    } else {
      EXPECT_FLOAT_EQ(m.reported_score(m.instances()[0]), 0.36f);
      EXPECT_FLOAT_EQ(m.reported_score(m.instances()[1]), 0.3f);
      EXPECT_EQ(m.view(), (std::vector<uint32_t>{0}));
    }
  }
}

TEST(MergeOnline, MergeThresholdClearsWeakPairsBeforeTheAssignment) {
  // Same boxes (IoU 1), so C = F·f. Stored A, B; new x, y with C(A,x) = 0.5, C(A,y) = 0.45, C(B,x) = 0.1,
  // C(B,y) < 0 (→ 0). ESAM's rule (T = 0) takes A–y + B–x (sum 0.55 > 0.5). With T = 0.2 the B–x entry is
  // cleared before the assignment, which then takes A–x, and y is registered: not the same as dropping
  // B–x after an unthresholded assignment (that would give A–y and a new x).
  const std::array<float, 6> box{0, 0, 0, 1, 1, 1};
  const std::vector<float> A{1, 0, 0}, B{0, 0.1155f, std::sqrt(1 - 0.1155f * 0.1155f)};
  const std::vector<float> x{0.5f, std::sqrt(0.75f), 0}, y{0.45f, -std::sqrt(1 - 0.45f * 0.45f), 0};
  for (double threshold : {0.0, 0.2}) {
    merge::MergerOptions o;
    o.rule = MergeRule::learned;
    o.merge_threshold = threshold;
    merge::OnlineMerger m(o, &test::ctx());
    FrameBuilder f0(8, 3), f1(8, 3);
    f0.add(0.5f, box, A, {0, 1}).add(0.5f, box, B, {2, 3});
    f1.add(0.5f, box, x, {4, 5}).add(0.5f, box, y, {6, 7});
    m.merge(f0.fi, identity_voxels(8), 0);
    const auto stats = m.merge(f1.fi, identity_voxels(8), 1);
    const auto& s = m.instances();
    if (threshold == 0) {
      ASSERT_EQ(s.size(), 2u);
      EXPECT_EQ(stats.matched, 2u);
      EXPECT_EQ(s[0].voxels, (std::vector<uint32_t>{0, 1, 6, 7}));  // A + y
      EXPECT_EQ(s[1].voxels, (std::vector<uint32_t>{2, 3, 4, 5}));  // B + x
    } else {
      ASSERT_EQ(s.size(), 3u);
      EXPECT_EQ(stats.matched, 1u);
      EXPECT_EQ(s[0].voxels, (std::vector<uint32_t>{0, 1, 4, 5}));  // A + x
      EXPECT_EQ(s[1].voxels, (std::vector<uint32_t>{2, 3}));
      EXPECT_EQ(s[2].voxels, (std::vector<uint32_t>{6, 7}));  // y on its own
    }
  }
}

TEST(MergeOnline, BadOptionsAreErrors) {
  for (double bad : {-0.1, std::nan("")}) {
    merge::MergerOptions o;
    o.rule = MergeRule::geometric;
    o.merge_threshold = bad;
    test::expect_error([&] { merge::OnlineMerger m(o, nullptr); }, "--merge-threshold");
    o.merge_threshold = 0;
    o.score_support = bad;
    test::expect_error([&] { merge::OnlineMerger m(o, nullptr); }, "--score-support");
  }
}

TEST(MergeOnline, BadFramesAreErrors) {
  auto m = learned_merger();
  FrameBuilder a(5, 2);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, {1, 0}, {0, 1});
  test::expect_error([&] { m.merge(a.fi, identity_voxels(4), 0); }, "mapped points");
  FrameBuilder nofeat(5, 0);
  nofeat.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, {0, 1});
  test::expect_error([&] { m.merge(nofeat.fi, identity_voxels(5), 0); }, "merge features");
}

// ---- against a brute-force reference of one merge step -------------------------------------------

namespace {

struct RefInstance {
  std::vector<uint32_t> voxels;
  double score;
  std::vector<double> feature;
  std::array<double, 6> box;
  uint32_t count;
  std::map<uint32_t, std::pair<uint32_t, uint32_t>> votes;  // voxel → (hits, seen), for mask voting
};

// The voted mask from the definition: voxels with hits ≥ fraction · seen.
std::vector<uint32_t> ref_voted(const RefInstance& r, double fraction) {
  std::vector<uint32_t> out;
  for (const auto& [v, hs] : r.votes)
    if (double(hs.first) >= fraction * double(hs.second)) out.push_back(v);
  return out;
}

double ref_iou(const std::array<double, 6>& a, const float* b) {
  double ov = 1, va = 1, vb = 1;
  for (int x = 0; x < 3; ++x) {
    ov *= std::max(0.0, std::min(a[3 + x], double(b[3 + x])) - std::max(a[x], double(b[x])));
    va *= a[3 + x] - a[x];
    vb *= double(b[3 + x]) - b[x];
  }
  return ov / std::max(va + vb - ov, 1e-6);
}

// Best Σ C over injective column → row maps (rows padded to ≥ cols), by enumerating all of them.
void best_assignment(const std::vector<double>& C, size_t rows, size_t cols, size_t col, std::vector<int>& cur,
                     std::vector<char>& used, double sum, double& best, std::vector<int>& best_map) {
  if (col == cols) {
    if (sum > best + 1e-12) best = sum, best_map = cur;
    return;
  }
  for (size_t r = 0; r < rows; ++r) {
    if (used[r]) continue;
    used[r] = 1, cur[col] = int(r);
    best_assignment(C, rows, cols, col + 1, cur, used, sum + C[r * cols + col], best, best_map);
    used[r] = 0;
  }
}

void ref_merge(std::vector<RefInstance>& state, const model::FrameInstances& fi, const std::vector<uint32_t>& vox,
               bool first) {
  const size_t K = fi.size(), N = size_t(fi.num_points), D = size_t(fi.merge_dim), M = state.size();
  std::vector<RefInstance> obs(K);
  for (size_t k = 0; k < K; ++k) {
    std::set<uint32_t> v;
    for (size_t i = 0; i < N; ++i)
      if (fi.masks[k * N + i]) v.insert(vox[i]);
    obs[k].voxels.assign(v.begin(), v.end());
    obs[k].score = fi.scores[k];
    obs[k].feature.assign(fi.merge_features.begin() + k * D, fi.merge_features.begin() + (k + 1) * D);
    for (int a = 0; a < 6; ++a) obs[k].box[size_t(a)] = fi.boxes[k * 6 + a];
    obs[k].count = 0;
    for (uint32_t v : obs[k].voxels) obs[k].votes[v] = {1, 1};
  }
  const std::set<uint32_t> sampled(vox.begin(), vox.end());
  if (first || M == 0 || K == 0) {
    for (auto& o : obs) state.push_back(o);
    return;
  }
  const size_t rows = std::max(M, K);
  std::vector<double> C(rows * K, 0.0);
  for (size_t m = 0; m < M; ++m)
    for (size_t k = 0; k < K; ++k) {
      double dot = 0;
      for (size_t d = 0; d < D; ++d) dot += state[m].feature[d] * obs[k].feature[d];
      C[m * K + k] = std::max(dot * ref_iou(state[m].box, &fi.boxes[k * 6]), 0.0);
    }
  std::vector<int> cur(K), map;
  std::vector<char> used(rows, 0);
  double best = -1;
  best_assignment(C, rows, K, 0, cur, used, 0.0, best, map);
  for (size_t k = 0; k < K; ++k) {
    const size_t m = size_t(map[k]);
    if (m < M && C[m * K + k] > 0) {
      auto& s = state[m];
      const double n = ++s.count;
      s.score = (s.score * n + obs[k].score) / (n + 1);
      for (size_t d = 0; d < D; ++d) s.feature[d] = (s.feature[d] * n + obs[k].feature[d]) / (n + 1);
      for (int a = 0; a < 6; ++a) s.box[size_t(a)] = (s.box[size_t(a)] * n + obs[k].box[size_t(a)]) / (n + 1);
      std::set<uint32_t> u(s.voxels.begin(), s.voxels.end());
      u.insert(obs[k].voxels.begin(), obs[k].voxels.end());
      s.voxels.assign(u.begin(), u.end());
      for (uint32_t v : s.voxels) {
        auto& hs = s.votes[v];  // a voxel new to the union starts at (0, 0)
        hs.first += obs[k].votes.count(v) ? 1u : 0u;
        hs.second += sampled.count(v) ? 1u : 0u;
      }
    }
  }
  for (size_t k = 0; k < K; ++k) {
    const size_t m = size_t(map[k]);
    if (!(m < M && C[m * K + k] > 0)) state.push_back(obs[k]);
  }
}

}  // namespace

TEST(MergeOnline, MatchesBruteForceReferenceOnRandomStreams) {
  SplitMix rng{42};
  size_t total_matched = 0, total_dropped = 0;
  for (int stream = 0; stream < 12; ++stream) {
    // Half the streams with mask voting (ESAM-VK extension), the others with ESAM's union.
    const double vote = stream % 2 ? 0.5 : 0.0;
    merge::MergerOptions o;
    o.rule = MergeRule::learned;
    o.mask_vote = vote;
    merge::OnlineMerger m(o, &test::ctx());
    std::vector<RefInstance> ref;
    const int32_t N = 40, D = 5;
    for (uint32_t t = 0; t < 6; ++t) {
      const size_t K = rng.next() % 5;  // 0..4 instances, so K_prev < K_cur and > both occur
      FrameBuilder fb(N, D);
      for (size_t k = 0; k < K; ++k) {
        std::vector<float> f(D);
        for (auto& x : f) x = rng.range(-0.3f, 1.f);  // mostly positive dots: many merges, some refusals
        std::array<float, 6> box;
        for (int a = 0; a < 3; ++a) {
          box[size_t(a)] = rng.range(0, 1.5f);
          box[size_t(a) + 3] = box[size_t(a)] + rng.range(0.2f, 1.5f);
        }
        std::vector<uint32_t> pts;
        for (uint32_t i = 0; i < uint32_t(N); ++i)
          if (rng.unit() < 0.3) pts.push_back(i);
        fb.add(rng.range(0.3f, 1.f), box, unit(f), pts);
      }
      std::vector<uint32_t> vox(N);
      for (auto& v : vox) v = uint32_t(rng.next() % 200);
      const auto s = m.merge(fb.fi, vox, t);
      total_matched += s.matched;
      ref_merge(ref, fb.fi, vox, t == 0);
      ASSERT_EQ(m.instances().size(), ref.size()) << "stream " << stream << " frame " << t;
      for (size_t i = 0; i < ref.size(); ++i) {
        const auto& got = m.instances()[i];
        EXPECT_EQ(got.voxels, ref[i].voxels);
        if (vote > 0) {
          const auto voted = ref_voted(ref[i], vote);
          EXPECT_EQ(m.mask(got), voted);
          total_dropped += ref[i].voxels.size() - voted.size();
        } else {
          EXPECT_EQ(m.mask(got), got.voxels);
        }
        EXPECT_EQ(got.count, ref[i].count);
        EXPECT_NEAR(got.score, ref[i].score, 1e-6);
        test::expect_close(got.feature, ref[i].feature, 1e-6, "feature");
        test::expect_close(std::vector<float>(got.box.begin(), got.box.end()),
                           std::vector<double>(ref[i].box.begin(), ref[i].box.end()), 1e-6, "box");
      }
    }
  }
  EXPECT_GT(total_matched, 10u) << "the random streams should exercise matching";
  EXPECT_GT(total_dropped, 0u) << "the voted streams should drop some voxels";
}

TEST(MergeOnline, MaskVoteDropsAVoxelThatOneObservationOfManyHad) {
  // Frame 0's mask bleeds onto voxels 4, 5; frames 1 and 2 sample them but leave them out, so they have
  // 1 hit in 3 sightings. Voxel 6 is in frame 2's mask only (1 of 1). Voxel 3 is not sampled in frame 1.
  for (double vote : {0.0, 0.5, 0.3}) {
    merge::MergerOptions o;
    o.rule = MergeRule::learned;
    o.mask_vote = vote;
    merge::OnlineMerger m(o, &test::ctx());
    const std::array<float, 6> box{0, 0, 0, 1, 1, 1};
    const auto f = unit({1, 0});
    FrameBuilder a(8, 2), b(8, 2), c(8, 2);
    a.add(0.5f, box, f, {0, 1, 2, 3, 4, 5});
    b.add(0.5f, box, f, {0, 1, 2});
    c.add(0.5f, box, f, {0, 1, 2, 3, 6});
    std::vector<uint32_t> vb = identity_voxels(8);
    vb[3] = 7;  // frame 1 samples no point in voxel 3
    m.merge(a.fi, identity_voxels(8), 0);
    m.merge(b.fi, vb, 1);
    m.merge(c.fi, identity_voxels(8), 2);
    ASSERT_EQ(m.instances().size(), 1u);
    const auto& inst = m.instances()[0];
    EXPECT_EQ(inst.voxels, (std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 6}));  // the union is kept either way
    if (vote == 0) EXPECT_EQ(m.mask(inst), inst.voxels);
    if (vote == 0.5) EXPECT_EQ(m.mask(inst), (std::vector<uint32_t>{0, 1, 2, 3, 6}));  // 3: 2 of 2
    if (vote == 0.3) EXPECT_EQ(m.mask(inst), inst.voxels);                             // 4, 5: 1/3 ≥ 0.3
  }
  merge::MergerOptions bad;
  bad.rule = MergeRule::geometric;
  bad.mask_vote = 1.5;
  test::expect_error([&] { merge::OnlineMerger m(bad, nullptr); }, "--mask-vote");
}

// ---- geometric rule ---------------------------------------------------------------------------------

namespace {
// Every voxel its own coarse cell, so the hand-built overlaps are exact voxel overlaps.
merge::MergeStats merge_cells(merge::OnlineMerger& m, const model::FrameInstances& fi, const std::vector<uint32_t>& vox,
                              uint32_t frame) {
  return m.merge(fi, vox, frame, std::vector<uint64_t>(vox.begin(), vox.end()));
}

merge::OnlineMerger geometric_merger() {
  merge::MergerOptions o;
  o.rule = MergeRule::geometric;
  return merge::OnlineMerger(o, nullptr);
}
}  // namespace

TEST(MergeGeometric, OverlappingObservationsMerge) {
  auto m = geometric_merger();
  FrameBuilder a(20, 0), b(20, 0);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, iota(0, 20));
  b.add(0.5f, {0.2f, 0, 0, 1.2f, 1, 1}, {}, iota(0, 20));
  merge_cells(m, a.fi, identity_voxels(20), 0);
  auto s = merge_cells(m, b.fi, identity_voxels(20, 10), 1);  // half of the new voxels already belong to it
  EXPECT_EQ(s.matched, 1u);
  EXPECT_EQ(m.instances()[0].voxels, iota(0, 30));
}

TEST(MergeGeometric, IdenticalObjectsFarApartStayTwo) {
  auto m = geometric_merger();
  FrameBuilder a(20, 0), b(20, 0);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, iota(0, 20));
  b.add(0.5f, {5, 0, 0, 6, 1, 1}, {}, iota(0, 20));
  merge_cells(m, a.fi, identity_voxels(20), 0);
  EXPECT_EQ(merge_cells(m, b.fi, identity_voxels(20, 20), 1).added, 1u);
}

TEST(MergeGeometric, SmallOverlapOrDisjointVoxelsDoNotMerge) {
  auto m = geometric_merger();
  FrameBuilder a(20, 0), b(20, 0);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, iota(0, 20));
  b.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, iota(0, 20));  // the same box, but only 4 of 20 voxels shared
  merge_cells(m, a.fi, identity_voxels(20), 0);
  EXPECT_EQ(merge_cells(m, b.fi, identity_voxels(20, 16), 1).added, 1u);
}

TEST(MergeGeometric, FragmentPrefersTheStoredInstanceOfItsSize) {
  auto m = geometric_merger();
  FrameBuilder a(40, 0), b(40, 0);
  a.add(0.5f, {0, 0, 0, 4, 4, 4}, {}, iota(0, 30));                              // large instance, voxels 0..29
  a.add(0.5f, {1, 1, 1, 2, 2, 2}, {}, iota(30, 40));                             // small one, voxels 30..39
  b.add(0.5f, {1, 1, 1, 2.1f, 2, 2}, {}, {0, 1, 2, 3, 30, 31, 32, 33, 34, 35});  // mostly the small one
  merge_cells(m, a.fi, identity_voxels(40), 0);
  merge_cells(m, b.fi, identity_voxels(40), 1);
  ASSERT_EQ(m.instances().size(), 2u);
  EXPECT_EQ(m.instances()[1].count, 1u);
  EXPECT_EQ(m.instances()[0].count, 0u);
}

TEST(MergeGeometric, NeedsCells) {
  auto m = geometric_merger();
  FrameBuilder a(4, 0);
  a.add(0.5f, {0, 0, 0, 1, 1, 1}, {}, iota(0, 4));
  test::expect_error([&] { m.merge(a.fi, identity_voxels(4), 0); }, "coarse cell");
}

TEST(MergeGeometric, SortedIntersectionMatchesSetReference) {
  SplitMix rng{7};
  for (int t = 0; t < 200; ++t) {
    std::set<uint32_t> a, b;
    const size_t na = rng.next() % 60, nb = rng.next() % 60;
    while (a.size() < na) a.insert(uint32_t(rng.next() % 100));
    while (b.size() < nb) b.insert(uint32_t(rng.next() % 100));
    size_t want = 0;
    for (auto x : a) want += b.count(x);
    EXPECT_EQ(merge::sorted_intersection_size(std::vector<uint32_t>(a.begin(), a.end()),
                                              std::vector<uint32_t>(b.begin(), b.end())),
              want);
    EXPECT_EQ(merge::sorted_intersection_size(std::vector<uint64_t>(a.begin(), a.end()),
                                              std::vector<uint64_t>(b.begin(), b.end())),
              want);
  }
}

// ---- voxel map --------------------------------------------------------------------------------------

TEST(MergeVoxelMap, FirstOccurrenceIndicesAndMeansMatchReference) {
  SplitMix rng{3};
  merge::VoxelMap map(0.02f);
  std::map<std::array<int64_t, 3>, uint32_t> ref_index;
  std::vector<std::array<double, 7>> ref_sum;  // x y z r g b n
  for (int batch = 0; batch < 3; ++batch) {
    const size_t n = 5000;
    std::vector<float> xyz(3 * n), rgb(3 * n);
    for (auto& x : xyz) x = rng.range(-0.3f, 0.3f);  // ~30³ voxels, many points per voxel
    for (auto& c : rgb) c = rng.range(0, 255);
    auto got = map.insert(xyz.data(), rgb.data(), n);
    for (size_t i = 0; i < n; ++i) {
      std::array<int64_t, 3> c;
      for (int a = 0; a < 3; ++a) c[size_t(a)] = int64_t(std::floor(xyz[3 * i + a] * (1.0f / 0.02f)));
      auto it = ref_index.find(c);
      if (it == ref_index.end()) {
        it = ref_index.emplace(c, uint32_t(ref_sum.size())).first;
        ref_sum.push_back({});
      }
      ASSERT_EQ(got[i], it->second) << "point " << i;
      auto& s = ref_sum[it->second];
      for (int a = 0; a < 3; ++a) s[size_t(a)] += xyz[3 * i + a], s[size_t(a) + 3] += rgb[3 * i + a];
      s[6] += 1;
    }
  }
  ASSERT_EQ(map.size(), ref_sum.size());
  std::vector<float> got_p;
  std::vector<double> want_p;
  for (uint32_t v = 0; v < map.size(); ++v) {
    auto p = map.position(v), c = map.color(v);
    got_p.insert(got_p.end(), {p[0], p[1], p[2], c[0], c[1], c[2]});
    for (int a = 0; a < 6; ++a) want_p.push_back(ref_sum[v][size_t(a)] / ref_sum[v][6]);
    EXPECT_EQ(map.count(v), uint32_t(ref_sum[v][6]));
  }
  test::expect_close(got_p, want_p, 1e-6, "voxel means");
  EXPECT_GT(map.memory_bytes(), map.size() * 64);
  // Coordinates and coarse cells (floor division, also for negative coordinates).
  for (uint32_t v = 0; v < map.size(); ++v) {
    const auto c = map.coord(v);
    const auto p = map.position(v);
    for (int a = 0; a < 3; ++a) EXPECT_EQ(c[size_t(a)], int32_t(std::floor(p[size_t(a)] * 50.0f))) << "voxel " << v;
  }
  std::map<std::array<int32_t, 3>, uint64_t> cell_of;
  for (uint32_t v = 0; v < map.size(); ++v) {
    auto c = map.coord(v);
    std::array<int32_t, 3> q;
    for (int a = 0; a < 3; ++a) q[size_t(a)] = int32_t(std::floor(double(c[size_t(a)]) / 4.0));
    auto [it, fresh] = cell_of.emplace(q, map.cell_key(v, 4));
    if (!fresh) EXPECT_EQ(it->second, map.cell_key(v, 4));
  }
  std::set<uint64_t> distinct;
  for (auto& [q, key] : cell_of) distinct.insert(key);
  EXPECT_EQ(distinct.size(), cell_of.size()) << "different cells must have different keys";
}

TEST(MergeVoxelMap, BadPointsAreErrors) {
  merge::VoxelMap map;
  const float nan_point[3] = {0, NAN, 0}, far_point[3] = {1e5f, 0, 0};
  test::expect_error([&] { map.insert(nan_point, nullptr, 1); }, "non-finite");
  test::expect_error([&] { map.insert(far_point, nullptr, 1); }, "beyond");
}
