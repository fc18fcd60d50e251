#include "merge/online_merger.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "esam/error.h"
#include "merge/assignment.h"

namespace esam::merge {

OnlineMerger::OnlineMerger(const MergerOptions& options, gpu::Context* ctx) : options_(options), ctx_(ctx) {
  require(options.rule != MergeRule::learned || ctx, "OnlineMerger", "the learned rule needs a GPU context");
  require(options.view_cap > 0, "OnlineMerger", "view cap must be positive");
  require(options.overlap_cell >= 1, "OnlineMerger", "overlap cell must be at least one voxel");
  require(std::isfinite(options.score_support) && options.score_support >= 0, "OnlineMerger",
          "score support (esam run --score-support) must be a finite number >= 0 (0: ESAM's running-mean score), got " +
              std::to_string(options.score_support));
  require(std::isfinite(options.merge_threshold) && options.merge_threshold >= 0, "OnlineMerger",
          "merge threshold (esam run --merge-threshold) must be a finite number >= 0 (0: ESAM's C > 0), got " +
              std::to_string(options.merge_threshold));
  require(std::isfinite(options.mask_vote) && options.mask_vote >= 0 && options.mask_vote <= 1, "OnlineMerger",
          "mask vote (esam run --mask-vote) must be a fraction in [0, 1] (0: ESAM's union of the merged masks), got " +
              std::to_string(options.mask_vote));
}

void OnlineMerger::clear() {
  state_.clear();
  frames_ = 0;
}

std::vector<FrameObservation> OnlineMerger::observe(const model::FrameInstances& fi,
                                                    const std::vector<uint32_t>& point_voxels,
                                                    const std::vector<uint64_t>& point_cells) const {
  const size_t K = fi.size(), N = size_t(fi.num_points);
  const char* where = "OnlineMerger::merge";
  require(point_voxels.size() == N, where,
          "the frame has " + std::to_string(point_voxels.size()) + " mapped points but masks of width " +
              std::to_string(N));
  require(fi.masks.size() == K * N, where, "masks are not K × N");
  require(fi.labels.size() == K && fi.boxes.size() == K * 6, where, "labels or boxes do not match the instance count");
  require(fi.merge_features.size() == K * size_t(fi.merge_dim), where, "merge features are not K × merge_dim");
  require(fi.queries.size() == K * size_t(fi.query_dim), where, "queries are not K × query_dim");
  if (options_.rule == MergeRule::learned)
    require(K == 0 || fi.merge_dim > 0, where, "the learned rule needs merge features");
  const bool cells = options_.rule == MergeRule::geometric;
  if (cells) require(point_cells.size() == N, where, "the geometric rule needs the coarse cell of every point");
  std::vector<FrameObservation> obs(K);
  for (size_t k = 0; k < K; ++k) {
    auto& o = obs[k];
    const uint8_t* mask = &fi.masks[k * N];
    for (size_t i = 0; i < N; ++i)
      if (mask[i]) o.voxels.push_back(point_voxels[i]);
    std::sort(o.voxels.begin(), o.voxels.end());
    o.voxels.erase(std::unique(o.voxels.begin(), o.voxels.end()), o.voxels.end());
    if (cells) {
      for (size_t i = 0; i < N; ++i)
        if (mask[i]) o.cells.push_back(point_cells[i]);
      std::sort(o.cells.begin(), o.cells.end());
      o.cells.erase(std::unique(o.cells.begin(), o.cells.end()), o.cells.end());
    }
    o.score = fi.scores[k];
    o.label = fi.labels[k];
    std::copy_n(&fi.boxes[k * 6], 6, o.box.begin());
    o.feature.assign(fi.merge_features.begin() + k * fi.merge_dim, fi.merge_features.begin() + (k + 1) * fi.merge_dim);
    o.query.assign(fi.queries.begin() + k * fi.query_dim, fi.queries.begin() + (k + 1) * fi.query_dim);
  }
  return obs;
}

namespace {

MergedInstance registered(FrameObservation&& o, uint32_t frame, bool vote) {
  MergedInstance m;
  m.voxels = std::move(o.voxels);
  if (vote) m.hits.assign(m.voxels.size(), 1), m.seen.assign(m.voxels.size(), 1);
  m.cells = std::move(o.cells);
  m.score = o.score;
  m.label = o.label;
  m.box = o.box;
  m.feature = std::move(o.feature);
  m.query = std::move(o.query);
  m.count = 0;
  m.first_frame = m.last_frame = frame;
  return m;
}

// The union of m's voxels and o's, with m's vote counts carried over: a voxel in o's mask gets a hit, and
// every voxel the frame sampled (frame_voxels, sorted unique) is seen once more.
void union_with_votes(MergedInstance& m, const std::vector<uint32_t>& add, const std::vector<uint32_t>& frame_voxels) {
  std::vector<uint32_t> voxels, hits, seen;
  voxels.reserve(m.voxels.size() + add.size());
  hits.reserve(voxels.capacity());
  seen.reserve(voxels.capacity());
  size_t i = 0, j = 0, f = 0;
  while (i < m.voxels.size() || j < add.size()) {
    const bool from_m = j == add.size() || (i < m.voxels.size() && m.voxels[i] <= add[j]);
    const bool from_o = i == m.voxels.size() || (j < add.size() && add[j] <= m.voxels[i]);
    const uint32_t v = from_m ? m.voxels[i] : add[j];
    while (f < frame_voxels.size() && frame_voxels[f] < v) ++f;
    const bool sampled = f < frame_voxels.size() && frame_voxels[f] == v;
    voxels.push_back(v);
    hits.push_back((from_m ? m.hits[i] : 0u) + (from_o ? 1u : 0u));
    seen.push_back((from_m ? m.seen[i] : 0u) + (sampled ? 1u : 0u));
    i += from_m, j += from_o;
  }
  m.voxels.swap(voxels);
  m.hits.swap(hits);
  m.seen.swap(seen);
}

void absorb(MergedInstance& m, const FrameObservation& o, uint32_t frame, const std::vector<uint32_t>* frame_voxels) {
  const uint32_t n = ++m.count;  // count first, then X ← (X·n + x)/(n+1)
  m.score = running_mean(m.score, o.score, n);
  for (int a = 0; a < 6; ++a) m.box[a] = running_mean(m.box[a], o.box[a], n);
  for (size_t d = 0; d < m.feature.size() && d < o.feature.size(); ++d)
    m.feature[d] = running_mean(m.feature[d], o.feature[d], n);
  for (size_t d = 0; d < m.query.size() && d < o.query.size(); ++d)
    m.query[d] = running_mean(m.query[d], o.query[d], n);
  if (frame_voxels) {
    union_with_votes(m, o.voxels, *frame_voxels);
  } else {
    std::vector<uint32_t> merged;
    merged.reserve(m.voxels.size() + o.voxels.size());
    std::set_union(m.voxels.begin(), m.voxels.end(), o.voxels.begin(), o.voxels.end(), std::back_inserter(merged));
    m.voxels.swap(merged);
  }
  if (!o.cells.empty()) {
    std::vector<uint64_t> cells;
    cells.reserve(m.cells.size() + o.cells.size());
    std::set_union(m.cells.begin(), m.cells.end(), o.cells.begin(), o.cells.end(), std::back_inserter(cells));
    m.cells.swap(cells);
  }
  m.last_frame = frame;
}

}  // namespace

MergeStats OnlineMerger::merge(const model::FrameInstances& fi, const std::vector<uint32_t>& point_voxels,
                               uint32_t frame, const std::vector<uint64_t>& point_cells) {
  auto obs = observe(fi, point_voxels, point_cells);
  MergeStats stats;
  stats.frame_instances = obs.size();
  const size_t M = state_.size(), K = obs.size();
  const bool vote = options_.mask_vote > 0;
  if (frames_++ == 0 || M == 0 || K == 0) {  // first frame (docs/inference.md §7.3), or nothing to match against
    for (auto& o : obs) state_.push_back(registered(std::move(o), frame, vote));
    stats.added = K;
    stats.total = state_.size();
    return stats;
  }
  if (options_.rule == MergeRule::learned && !state_.empty())
    require(state_[0].feature.size() == obs[0].feature.size(), "OnlineMerger::merge",
            "merge feature length changed from " + std::to_string(state_[0].feature.size()) + " to " +
                std::to_string(obs[0].feature.size()));
  const std::vector<float> C =
      options_.rule == MergeRule::learned
          ? learned_similarity(*ctx_, state_, obs, options_.class_aware, options_.use_box, options_.use_feature)
          : geometric_similarity(state_, obs, options_.min_overlap, options_.box_margin);
  // docs/inference.md §7.4: zero rows up to K_cur when K_prev < K_cur, so every column gets a row.
  const size_t rows = std::max(M, K);
  std::vector<double> W(rows * K, 0.0);
  // C ≥ 0 already, so clearing entries ≤ 0 is ESAM's rule exactly; a threshold clears more.
  for (size_t m = 0; m < M; ++m)
    for (size_t k = 0; k < K; ++k) W[m * K + k] = C[m * K + k] > options_.merge_threshold ? C[m * K + k] : 0.0;
  const auto row_to_col = max_weight_assignment(W, uint32_t(rows), uint32_t(K));
  std::vector<uint32_t> frame_voxels;  // what this frame sampled, for the mask votes
  if (vote) {
    frame_voxels = point_voxels;
    std::sort(frame_voxels.begin(), frame_voxels.end());
    frame_voxels.erase(std::unique(frame_voxels.begin(), frame_voxels.end()), frame_voxels.end());
  }
  std::vector<char> matched(K, 0);
  for (size_t m = 0; m < M; ++m) {
    const int32_t k = row_to_col[m];
    if (k < 0 || !(W[m * K + size_t(k)] > 0)) continue;  // only pairs with C > 0 (padded rows never)
    absorb(state_[m], obs[size_t(k)], frame, vote ? &frame_voxels : nullptr);
    matched[size_t(k)] = 1;
    ++stats.matched;
  }
  for (size_t k = 0; k < K; ++k)
    if (!matched[k]) {
      state_.push_back(registered(std::move(obs[k]), frame, vote));
      ++stats.added;
    }
  stats.total = state_.size();
  return stats;
}

std::vector<uint32_t> OnlineMerger::view() const {
  std::vector<uint32_t> idx(state_.size());
  std::iota(idx.begin(), idx.end(), 0u);
  if (idx.size() <= options_.view_cap) return idx;
  std::vector<float> score(state_.size());
  for (size_t i = 0; i < state_.size(); ++i) score[i] = reported_score(state_[i]);
  std::stable_sort(idx.begin(), idx.end(), [&](uint32_t a, uint32_t b) { return score[a] > score[b]; });
  idx.resize(options_.view_cap);
  return idx;
}

float OnlineMerger::reported_score(const MergedInstance& m) const {
  if (!(options_.score_support > 0)) return m.score;  // ESAM's score, bit for bit
  const double n = double(m.count) + 1;
  return float(double(m.score) * n / (n + options_.score_support));
}

std::vector<uint32_t> OnlineMerger::mask(const MergedInstance& m) const {
  if (!(options_.mask_vote > 0) || m.hits.size() != m.voxels.size()) return m.voxels;
  std::vector<uint32_t> kept;
  for (size_t i = 0; i < m.voxels.size(); ++i)
    if (double(m.hits[i]) >= options_.mask_vote * double(m.seen[i])) kept.push_back(m.voxels[i]);
  return kept;
}

size_t OnlineMerger::memory_bytes() const {
  size_t bytes = state_.capacity() * sizeof(MergedInstance);
  for (const auto& m : state_)
    bytes += (m.voxels.capacity() + m.hits.capacity() + m.seen.capacity()) * sizeof(uint32_t) +
             m.cells.capacity() * sizeof(uint64_t) + (m.feature.capacity() + m.query.capacity()) * sizeof(float);
  return bytes;
}

}  // namespace esam::merge
