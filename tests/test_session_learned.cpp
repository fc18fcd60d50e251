// The learned merging rule through the OnlineSession: a stand-in segmenter with merge features (the real
// network implements the same FrameSegmenter interface), the similarity on the device.
#include <cmath>
#include <map>

#include "session/online_session.h"
#include "harness.h"
#include "kernel_expect.h"
#include "test_session_scene.h"

using namespace esam;

namespace {

// Every superpoint with > 100 points is an instance whose merge feature is its unit mean normalised colour
// (padded to 8 dims): the same surface gives the same feature in every frame.
class ColourFeatureSegmenter : public session::FrameSegmenter {
 public:
  std::string name() const override { return "test: colour features"; }
  model::FrameInstances segment(const model::FrameInput& in) override {
    const size_t N = in.num_points();
    std::map<int32_t, std::vector<size_t>> members;
    for (size_t i = 0; i < N; ++i) members[in.superpoints[i]].push_back(i);
    model::FrameInstances out;
    out.num_points = int32_t(N);
    out.merge_dim = 8;
    for (auto& [sp, idx] : members) {
      if (idx.size() <= 100) continue;
      std::vector<uint8_t> mask(N, 0);
      std::array<float, 6> box = {1e30f, 1e30f, 1e30f, -1e30f, -1e30f, -1e30f};
      double c[3] = {0, 0, 0};
      for (size_t i : idx) {
        mask[i] = 1;
        for (int a = 0; a < 3; ++a) {
          box[size_t(a)] = std::min(box[size_t(a)], in.xyz[3 * i + a]);
          box[size_t(a) + 3] = std::max(box[size_t(a) + 3], in.xyz[3 * i + a]);
          c[a] += in.rgb[3 * i + a];
        }
      }
      for (int a = 0; a < 3; ++a) box[size_t(a)] -= 0.05f, box[size_t(a) + 3] += 0.05f;  // planes get a volume
      const double n = std::sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
      std::vector<float> f(8, 0.0f);
      for (int a = 0; a < 3; ++a) f[size_t(a)] = float(c[a] / n);
      out.masks.insert(out.masks.end(), mask.begin(), mask.end());
      out.scores.push_back(0.5f + 0.4f * float(idx.size()) / float(N));
      out.labels.push_back(0);
      out.boxes.insert(out.boxes.end(), box.begin(), box.end());
      out.merge_features.insert(out.merge_features.end(), f.begin(), f.end());
    }
    return out;
  }
};

}  // namespace

TEST(SessionLearned, ColourFeaturesMergeEachSurfaceIntoOneInstance) {
  session::SessionOptions o;
  o.merge = merge::MergeRule::learned;
  session::OnlineSession s(&test::ctx(), o, std::make_unique<ColourFeatureSegmenter>());
  const test::SyntheticRoom room;
  size_t matched = 0;
  for (size_t t = 0; t < 12; ++t) {
    const auto r = s.push(room.frame(t));
    matched += r.merge.matched;
    if (t > 0) EXPECT_GT(r.merge.matched, 0u) << "frame " << t;
  }
  EXPECT_GT(matched, 20u);
  // Surfaces seen in these frames each appear once: count instances by their feature (= surface colour).
  std::map<std::array<int, 3>, int> by_colour;
  for (const auto& m : s.merger().instances()) {
    std::array<int, 3> key;
    for (int a = 0; a < 3; ++a) key[size_t(a)] = int(std::lround(m.feature[size_t(a)] * 20));
    ++by_colour[key];
    EXPECT_NEAR(m.feature[3], 0.0, 1e-7);
  }
  size_t repeated = 0;
  for (auto& [k, n] : by_colour) repeated += n > 1;
  std::printf("[ learned ] %zu instances, %zu distinct features, %zu repeated, %zu matches\n",
              s.merger().instances().size(), by_colour.size(), repeated, matched);
  EXPECT_LE(repeated, 2u) << "a surface split into several instances";
  // Without a device the learned rule is refused.
  test::expect_error([&] { session::OnlineSession(nullptr, o, std::make_unique<ColourFeatureSegmenter>()); },
                     "GPU context");
}
