// Fake-SAM masks from a rendered frame's ground truth: each behaviour of a preset switched on alone
// against what it must produce, and determinism per seed.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include <opencv2/imgproc.hpp>

#include "synth/fake_sam.h"
#include "synth/options.h"
#include "synth/trajectory.h"

using namespace esam::synth;

namespace {

// Frame 0 of a scene (the table and the chairs around it, past the lamp) at 160×120.
const GtFrame& frame() {
  static const GtFrame g = [] {
    const Scene scene = build_scene(77);
    const auto poses = make_trajectory(scene, 8, false, 77);
    return ground_truth_frame(scene, render(scene, poses[0], scaled_intrinsics(160, 120), 160, 120));
  }();
  return g;
}

std::string key(const cv::Mat& m) { return std::string(reinterpret_cast<const char*>(m.data), m.total()); }

cv::Mat region(const std::vector<uint16_t>& img, uint16_t v) {
  cv::Mat m(frame().height, frame().width, CV_8UC1, cv::Scalar(0));
  for (size_t i = 0; i < img.size(); ++i) m.data[i] = img[i] == v ? 255 : 0;
  return m;
}

MaskPreset quiet(const std::string& name) {
  MaskPreset p;
  p.name = name;
  p.blob_factor = 1;
  return p;
}

std::map<uint16_t, std::set<uint16_t>> parts_by_instance() {
  std::map<uint16_t, std::set<uint16_t>> out;
  for (size_t i = 0; i < frame().instance.size(); ++i)
    if (frame().instance[i]) out[frame().instance[i]].insert(frame().part[i]);
  return out;
}

}  // namespace

TEST(SynthMasks, FrameHasSeveralMultiPartAndTouchingInstances) {
  const auto parts = parts_by_instance();
  ASSERT_GE(parts.size(), 4u);
  size_t multi = 0;
  for (const auto& [i, p] : parts) multi += p.size() >= 2;
  EXPECT_GE(multi, 2u);
}

TEST(SynthMasks, NoNoiseGivesExactWholes) {
  const auto masks = fake_sam_masks(frame(), quiet("plain"), 1);
  std::multiset<std::string> got, want;
  for (const auto& m : masks) got.insert(key(m));
  for (const auto& [i, p] : parts_by_instance()) want.insert(key(region(frame().instance, i)));
  EXPECT_TRUE(got == want);
}

TEST(SynthMasks, PartsNestingAndMisses) {
  MaskPreset p = quiet("parts");
  p.p_part = 1;
  const auto masks = fake_sam_masks(frame(), p, 2);
  std::multiset<std::string> got, want;
  for (const auto& m : masks) got.insert(key(m));
  for (const auto& [i, parts] : parts_by_instance()) {
    if (parts.size() >= 2)
      for (uint16_t part : parts) want.insert(key(region(frame().part, part)));
    else
      want.insert(key(region(frame().instance, i)));
  }
  EXPECT_TRUE(got == want);
  p.p_nest = 1;  // every part plus the whole
  const auto nested = fake_sam_masks(frame(), p, 2);
  size_t multi = 0;
  for (const auto& [i, parts] : parts_by_instance()) multi += parts.size() >= 2;
  EXPECT_EQ(nested.size(), masks.size() + multi);
  p = quiet("miss");
  p.p_miss = 1, p.p_stuff = 1;  // all things missed: only stuff surfaces remain
  for (const auto& m : fake_sam_masks(frame(), p, 3))
    for (size_t k = 0; k < m.total(); ++k) ASSERT_TRUE(!m.data[k] || !frame().instance[k]);
}

TEST(SynthMasks, MergesCoverTouchingNeighbours) {
  MaskPreset p = quiet("merge");
  p.p_merge = 1;
  const auto masks = fake_sam_masks(frame(), p, 4);
  size_t merged = 0;
  for (const auto& m : masks) {
    std::set<uint16_t> ids;
    for (size_t k = 0; k < m.total(); ++k)
      if (m.data[k]) ids.insert(frame().instance[k]);
    ASSERT_LE(ids.size(), 2u);
    if (ids.size() == 2) {
      ++merged;
      const auto a = *ids.begin(), b = *ids.rbegin();
      EXPECT_EQ(key(m), key(region(frame().instance, a) | region(frame().instance, b)));
    }
  }
  EXPECT_GE(merged, 1u);
}

TEST(SynthMasks, BleedAddsOnlyFartherPixelsNearTheMask) {
  MaskPreset p = quiet("bleed");
  p.p_bleed = 1, p.bleed_px = 3;
  const auto masks = fake_sam_masks(frame(), p, 5);
  const int w = frame().width, h = frame().height;
  size_t added = 0;
  for (const auto& m : masks) {
    // The instance it came from: the most common id under it.
    std::map<uint16_t, size_t> votes;
    for (size_t k = 0; k < m.total(); ++k)
      if (m.data[k]) ++votes[frame().instance[k]];
    uint16_t id = 0;
    for (const auto& [i, n] : votes)
      if (i && (!id || n > votes[id])) id = i;
    const cv::Mat gt = region(frame().instance, id);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const size_t k = size_t(v) * w + u;
        if (gt.data[k]) {
          ASSERT_TRUE(m.data[k]) << "bleeding never removes pixels";
          continue;
        }
        if (!m.data[k]) continue;
        ++added;
        float nearest = 1e9f;
        for (int dv = -3; dv <= 3; ++dv)
          for (int du = -3; du <= 3; ++du) {
            const int x = u + du, y = v + dv;
            if (x >= 0 && y >= 0 && x < w && y < h && gt.data[size_t(y) * w + x])
              nearest = std::min(nearest, frame().depth[size_t(y) * w + x]);
          }
        ASSERT_GT(frame().depth[k], nearest + 0.1f) << "added pixel is not behind the mask";
      }
  }
  EXPECT_GT(added, 0u);
}

TEST(SynthMasks, PresetsAreDeterministicAndNoisyOnesDiffer) {
  for (const auto& name : mask_preset_names()) {
    const MaskPreset p = mask_preset(name);
    const auto a = fake_sam_masks(frame(), p, 9), b = fake_sam_masks(frame(), p, 9);
    ASSERT_EQ(a.size(), b.size()) << name;
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(key(a[k]), key(b[k])) << name;
      ASSERT_GT(cv::countNonZero(a[k]), 0) << name;
    }
  }
  // Across seeds the noisy presets change the mask set; the oracle only its order.
  for (const char* name : {"sam-like", "fastsam-like"}) {
    bool differs = false;
    const auto a = fake_sam_masks(frame(), mask_preset(name), 1);
    std::multiset<std::string> sa;
    for (const auto& m : a) sa.insert(key(m));
    for (uint64_t s = 2; s < 6 && !differs; ++s) {
      std::multiset<std::string> sb;
      for (const auto& m : fake_sam_masks(frame(), mask_preset(name), s)) sb.insert(key(m));
      differs = sa != sb;
    }
    EXPECT_TRUE(differs) << name;
  }
  std::multiset<std::string> o1, o2;
  for (const auto& m : fake_sam_masks(frame(), mask_preset("oracle"), 1)) o1.insert(key(m));
  for (const auto& m : fake_sam_masks(frame(), mask_preset("oracle"), 2)) o2.insert(key(m));
  EXPECT_TRUE(o1 == o2);
}
