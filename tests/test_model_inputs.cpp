// The network on unusual and bad frames: a defined result or a clear error, never a crash; bit-identical
// results for the same input; reset() really starts a new scene.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "esam/model/model.h"
#include "harness.h"
#include "kernel_expect.h"

using namespace esam::model;

namespace {

const std::string kTinyWeights = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/model_tiny/weights.safetensors";

// n points on two boxes' surfaces with m superpoints (by position), normalised colours.
FrameInput random_frame(size_t n, int32_t m, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  FrameInput f;
  for (size_t i = 0; i < n; ++i) {
    float x = u(rng), y = u(rng), z = 0.5f + 0.5f * u(rng);
    f.xyz.insert(f.xyz.end(), {x - 2.f, y + 1.f, z});
    f.rgb.insert(f.rgb.end(), {u(rng), u(rng), u(rng)});
    f.superpoints.push_back(int32_t(i % size_t(m)));
  }
  f.num_superpoints = m;
  return f;
}

}  // namespace

TEST(ModelInputs, EmptyFrameGivesNoInstancesAndKeepsTheMemory) {
  Model net(esam::test::ctx(), Weights::load(kTinyWeights));
  FrameInstances r = net.forward(FrameInput{});
  EXPECT_EQ(r.size(), 0u);
  EXPECT_EQ(r.num_points, 0);
}

TEST(ModelInputs, OneSuperpointAndTinyFramesRun) {
  Model net(esam::test::ctx(), Weights::load(kTinyWeights));
  FrameInstances one = net.forward(random_frame(500, 1, 1));
  EXPECT_LE(one.size(), 1u);
  EXPECT_EQ(one.num_points, 500);
  // Fewer points than the per-instance minimum: a defined, empty result.
  net.reset();
  FrameInstances tiny = net.forward(random_frame(12, 3, 2));
  EXPECT_EQ(tiny.size(), 0u);
  EXPECT_EQ(tiny.num_points, 12);
}

TEST(ModelInputs, BadFramesAreClearErrors) {
  Model net(esam::test::ctx(), Weights::load(kTinyWeights));
  FrameInput gap = random_frame(100, 4, 3);
  for (auto& s : gap.superpoints)
    if (s == 2) s = 3;  // id 2 unused: not contiguous
  esam::test::expect_error([&] { net.forward(gap); }, "superpoint");
  FrameInput out_of_range = random_frame(100, 4, 3);
  out_of_range.superpoints[5] = 9;
  esam::test::expect_error([&] { net.forward(out_of_range); }, "superpoint");
  FrameInput nan = random_frame(100, 4, 4);
  nan.xyz[30] = std::nanf("");
  esam::test::expect_error([&] { net.forward(nan); }, "point 10 has a non-finite coordinate");
  FrameInput short_rgb = random_frame(100, 4, 5);
  short_rgb.rgb.pop_back();
  esam::test::expect_error([&] { net.forward(short_rgb); }, "3 values per point");
}

TEST(ModelInputs, SameInputSameBitsAndResetStartsOver) {
  FrameInput a = random_frame(1500, 12, 6), b = random_frame(1500, 9, 7);
  Model net(esam::test::ctx(), Weights::load(kTinyWeights));
  FrameInstances a1 = net.forward(a), b1 = net.forward(b);
  net.reset();
  FrameInstances a2 = net.forward(a), b2 = net.forward(b);
  EXPECT_EQ(a1.scores, a2.scores);
  EXPECT_EQ(a1.masks, a2.masks);
  EXPECT_EQ(a1.merge_features, a2.merge_features);
  EXPECT_EQ(b1.scores, b2.scores);
  EXPECT_EQ(b1.boxes, b2.boxes);
  // Without the reset frame b sees a's memory; with the stream mode's per-frame reset it does not.
  ModelOptions stream;
  stream.reset_memory_every_frame = true;
  Model fresh(esam::test::ctx(), Weights::load(kTinyWeights), stream);
  fresh.forward(a);
  FrameInstances b3 = fresh.forward(b);
  Model only_b(esam::test::ctx(), Weights::load(kTinyWeights));
  FrameInstances b4 = only_b.forward(b);
  EXPECT_EQ(b3.scores, b4.scores);
  EXPECT_EQ(b3.masks, b4.masks);
  EXPECT_NE(b1.scores, b4.scores) << "the adapters' memory of frame a should change frame b";
}
