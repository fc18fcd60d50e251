// The per-frame latency statistics of a run (session/run_summary.h): nearest-rank percentiles over the
// processed frames, the first frame apart, skipped frames left out.
#include <gtest/gtest.h>

#include "session/run_summary.h"

using esam::session::FrameResult;

namespace {

FrameResult frame(size_t index, double ms, bool skipped = false) {
  FrameResult r;
  r.index = index;
  r.total_ms = ms;
  r.skipped = skipped;
  return r;
}

}  // namespace

TEST(RunSummaryLatency, NearestRankPercentilesOverProcessedFrames) {
  std::vector<FrameResult> frames{frame(0, 0.5, true), frame(1, 900)};      // a skipped frame, then the first
  for (size_t i = 2; i <= 100; ++i) frames.push_back(frame(i, double(i)));  // 2 … 100 ms
  const auto st = esam::session::latency_stats(frames);
  EXPECT_EQ(st.frames, 100u);
  EXPECT_EQ(st.first_ms, 900);
  EXPECT_EQ(st.max_ms, 900);
  EXPECT_EQ(st.max_index, 1u);
  // Sorted: 2, 3, …, 100, 900. Rank ceil(0.5·100) = 50 → 51; rank 95 → 96; rank 99 → 100.
  EXPECT_EQ(st.p50_ms, 51);
  EXPECT_EQ(st.p95_ms, 96);
  EXPECT_EQ(st.p99_ms, 100);
  EXPECT_DOUBLE_EQ(st.mean_ms, (900.0 + (2 + 100) * 99 / 2.0) / 100);
  EXPECT_NE(esam::session::latency_line(st).find("p99 100.0"), std::string::npos);
}

TEST(RunSummaryLatency, NoProcessedFrameGivesZeros) {
  const auto st = esam::session::latency_stats({frame(0, 5, true)});
  EXPECT_EQ(st.frames, 0u);
  EXPECT_EQ(st.p50_ms, 0);
}

// Memory is sampled at stream positions 0, 100, 200, … and at the last frame, with each frame's counters.
TEST(RunSummaryMemory, SampledEveryHundredFramesAndAtTheLast) {
  std::vector<FrameResult> frames(250);
  for (size_t i = 0; i < frames.size(); ++i) {
    frames[i].index = i;
    frames[i].host_rss_bytes = 1000 + i, frames[i].device_bytes = 2000 + i, frames[i].state_bytes = 3000 + i;
    frames[i].map_points = 10 * i, frames[i].merge.total = i / 10;
  }
  const auto samples = esam::session::memory_samples(frames);
  ASSERT_EQ(samples.size(), 4u);
  const size_t at[] = {0, 100, 200, 249};
  for (size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(samples[k]["frame"].get<size_t>(), at[k]);
    EXPECT_EQ(samples[k]["host_rss_bytes"].get<uint64_t>(), 1000 + at[k]);
    EXPECT_EQ(samples[k]["device_bytes"].get<uint64_t>(), 2000 + at[k]);
    EXPECT_EQ(samples[k]["state_bytes"].get<uint64_t>(), 3000 + at[k]);
    EXPECT_EQ(samples[k]["map_points"].get<size_t>(), 10 * at[k]);
    EXPECT_EQ(samples[k]["stored"].get<size_t>(), at[k] / 10);
  }
  EXPECT_EQ(esam::session::memory_samples(std::vector<FrameResult>(1)).size(), 1u);
  EXPECT_TRUE(esam::session::memory_samples({}).empty());
}
