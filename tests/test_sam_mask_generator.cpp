// SAM's host-side mask post-processing (host/sam): the upsampling against PyTorch's F.interpolate
// (tests/fixtures/sam_postprocess, tools/reference/make_sam_postprocess_fixture.py), the stability score,
// the filters, NMS, the two policies, small-region removal and the depth-edge cut. CPU only.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "esam/error.h"
#include "model/npy.h"
#include "sam/mask_filters.h"
#include "sam/mask_generator.h"
#include "sam/mask_postprocess.h"
#include "sam/model_frame.h"
#include "sam/upsample.h"

namespace {

using namespace esam::sam;

const std::string kFixture = std::string(ESAM_TEST_SOURCE_DIR) + "/fixtures/sam_postprocess/";

struct Fixture {
  int L, S, H, W, rh, rw;
  std::vector<float> low, up, stability;
  Fixture() {
    nlohmann::json meta;
    std::ifstream(kFixture + "meta.json") >> meta;
    L = meta["L"], S = meta["S"], H = meta["H"], W = meta["W"], rh = meta["resized_h"], rw = meta["resized_w"];
    low = esam::model::read_npy(kFixture + "low_res.npy").as_f32();
    up = esam::model::read_npy(kFixture + "upsampled.npy").as_f32();
    stability = esam::model::read_npy(kFixture + "stability.npy").as_f32();
  }
};

double max_rel_error(const cv::Mat& got, const float* want) {
  double worst = 0;
  for (int y = 0; y < got.rows; ++y)
    for (int x = 0; x < got.cols; ++x) {
      const double w = want[size_t(y) * got.cols + x];
      worst = std::max(worst, std::abs(got.at<float>(y, x) - w) / std::max(1.0, std::abs(w)));
    }
  return worst;
}

TEST(SamUpsample, ModelFrameAsSamPredictor) {
  const ModelFrame f(640, 480);
  EXPECT_EQ(f.resized_width, 1024);
  EXPECT_EQ(f.resized_height, 768);
  EXPECT_DOUBLE_EQ(f.scale(), 1.6);
  EXPECT_DOUBLE_EQ(f.model_x(100), 160);
  EXPECT_DOUBLE_EQ(f.model_y(479), 479 * 1.6);
  // 50×37 at S = 64: the rounded height 47 makes the y mapping 47/37, not s = 1.28.
  const ModelFrame g(50, 37, 64);
  EXPECT_EQ(g.resized_width, 64);
  EXPECT_EQ(g.resized_height, 47);
  EXPECT_DOUBLE_EQ(g.model_x(25), 32);
  EXPECT_DOUBLE_EQ(g.model_y(37), 47);
  EXPECT_THROW(ModelFrame(0, 10), esam::Error);
}

TEST(SamUpsample, MatchesPyTorchInterpolate) {
  const Fixture fx;
  const ModelFrame frame(fx.W, fx.H, fx.S);
  ASSERT_EQ(frame.resized_height, fx.rh);
  ASSERT_EQ(frame.resized_width, fx.rw);
  const LogitUpsampler up(frame, fx.L);
  for (int k = 0; k < 3; ++k) {
    const cv::Mat got = up.logits(fx.low.data() + size_t(k) * fx.L * fx.L);
    ASSERT_EQ(got.rows, fx.H);
    ASSERT_EQ(got.cols, fx.W);
    EXPECT_LT(max_rel_error(got, fx.up.data() + size_t(k) * fx.H * fx.W), 1e-5) << "output " << k;
    // The two-step form (S×S intermediate, crop, resize) gives the same numbers.
    const cv::Mat low(fx.L, fx.L, CV_32FC1, const_cast<float*>(fx.low.data() + size_t(k) * fx.L * fx.L));
    const cv::Mat big = resize_bilinear_half_pixel(low, fx.S, fx.S);
    const cv::Mat two = resize_bilinear_half_pixel(big(cv::Rect(0, 0, fx.rw, fx.rh)).clone(), fx.H, fx.W);
    EXPECT_LT(max_rel_error(two, fx.up.data() + size_t(k) * fx.H * fx.W), 1e-5) << "output " << k;
    // The mask is logit > threshold of the same numbers.
    const cv::Mat m = up.mask(fx.low.data() + size_t(k) * fx.L * fx.L, 0.f);
    EXPECT_EQ(cv::countNonZero(m), cv::countNonZero(got > 0.f));
  }
}

TEST(SamUpsample, StabilityLowResVersusFullResolution) {
  const Fixture fx;
  const ModelFrame frame(fx.W, fx.H, fx.S);
  const LogitUpsampler up(frame, fx.L);
  const int vr = int(std::ceil(double(fx.rh) * fx.L / fx.S)), vc = int(std::ceil(double(fx.rw) * fx.L / fx.S));
  for (int k = 0; k < 3; ++k) {
    const cv::Mat full = up.logits(fx.low.data() + size_t(k) * fx.L * fx.L);
    const float s_full = stability_score(full.ptr<float>(), fx.W, fx.H, fx.W, 0.f, 1.f);
    EXPECT_NEAR(s_full, fx.stability[k], 1e-6) << "output " << k;  // as SAM at full resolution
    const float s_low = stability_score(fx.low.data() + size_t(k) * fx.L * fx.L, fx.L, vr, vc, 0.f, 1.f);
    std::printf("stability output %d: full resolution %.4f (PyTorch %.4f), low-res %.4f, difference %+.4f\n", k, s_full,
                fx.stability[k], s_low, s_low - s_full);
    // A measurement: at L = 16 a mask spans a few dozen low-res pixels, so the two differ by up to ~0.15
    // here (on the real model's 256² outputs by about 0.005 on average, see below).
    EXPECT_NEAR(s_low, s_full, 0.2) << "output " << k;
  }
}

// The real model's decoder outputs for 16 grid prompts on a 640×480 frame, when tools/fetch_sam.sh has
// installed them (models/sam/golden, git-ignored): low-res against full-resolution stability, and both
// policies end to end.
TEST(SamUpsample, RealDecoderOutputsWhenInstalled) {
  const std::string g = std::string(ESAM_TEST_SOURCE_DIR) + "/../models/sam/golden/";
  if (!std::ifstream(g + "low_res_logits.npy")) GTEST_SKIP() << "no " << g;
  const auto low = esam::model::read_npy(g + "low_res_logits.npy");
  const auto prompts = esam::model::read_npy(g + "prompts.npy").as_f32();  // model frame (scale 1.6)
  DecoderOutputs d;
  d.prompts = int(low.shape[0]), d.low_res = int(low.shape[2]);
  d.logits = low.as_f32();
  d.iou = esam::model::read_npy(g + "iou_predictions.npy").as_f32();
  for (int p = 0; p < d.prompts; ++p)
    d.points.emplace_back(prompts[size_t(p) * 2] / 1.6f, prompts[size_t(p) * 2 + 1] / 1.6f);
  const ModelFrame frame(640, 480);
  const LogitUpsampler up(frame, d.low_res);
  const size_t LL = size_t(d.low_res) * d.low_res;
  double sum = 0, worst = 0;
  for (int i = 0; i < d.prompts * 3; ++i) {
    const cv::Mat full = up.logits(d.logits.data() + i * LL);
    const float s_full = stability_score(full.ptr<float>(), 640, 480, 640, 0.f, 1.f);
    const float s_low = stability_score(d.logits.data() + i * LL, d.low_res, 192, 256, 0.f, 1.f);
    sum += std::abs(s_low - s_full), worst = std::max(worst, double(std::abs(s_low - s_full)));
  }
  std::printf("real outputs: |low-res − full-resolution stability| mean %.4f, max %.4f over %d\n",
              sum / (d.prompts * 3), worst, d.prompts * 3);
  EXPECT_LT(worst, 0.05);
  for (MaskPolicy policy : {MaskPolicy::sam, MaskPolicy::whole})
    for (bool full : {false, true}) {
      GeneratorOptions o;
      o.policy = policy, o.stability_at_full_resolution = full;
      const auto r = generate_masks(d, frame, o);
      std::printf("  %s%s\n", format_stats(r.stats, policy).c_str(), full ? " (full-resolution stability)" : "");
      EXPECT_GT(r.stats.kept, 0);
      for (const auto& m : r.masks) EXPECT_EQ(m.area, cv::countNonZero(m.mask));
    }
}

TEST(SamFilters, StabilityScoreOnHandMadeLogits) {
  // 4×4 logits with a 3-column valid region: > +1 at 3 pixels, > −1 at 6; the padded column holds
  // large values that must not count.
  const float l[16] = {2,    2,  0,  9,  //
                       2,    0,  -3, 9,  //
                       0.5f, -2, -2, 9,  //
                       -2,   -2, -2, 9};
  EXPECT_FLOAT_EQ(stability_score(l, 4, 4, 3, 0.f, 1.f), 3.f / 6.f);
  EXPECT_FLOAT_EQ(stability_score(l, 4, 4, 4, 0.f, 1.f), 7.f / 10.f);
  EXPECT_EQ(count_above(l, 4, 4, 3, 0.f), 4);
  // Offset 0.25: > 0.25 at 4, > −0.25 at 6 (the zeros count).
  EXPECT_FLOAT_EQ(stability_score(l, 4, 4, 3, 0.f, 0.25f), 4.f / 6.f);
  const float none[4] = {-5, -5, -5, -5};
  EXPECT_EQ(stability_score(none, 2, 2, 2, 0.f, 1.f), 0.f);
}

TEST(SamFilters, BoxNmsOrderTiesAndStrictThreshold) {
  // Boxes 0 and 1 overlap heavily; 2 is separate; 3 is identical to 2.
  const std::vector<Box> boxes = {{0, 0, 10, 10}, {1, 0, 11, 10}, {20, 20, 30, 30}, {20, 20, 30, 30}};
  EXPECT_NEAR(box_iou(boxes[0], boxes[1]), 90.0 / 110.0, 1e-12);
  // The higher score wins; equal scores keep the given order (2 before 3).
  EXPECT_EQ(box_nms(boxes, {0.5f, 0.9f, 0.7f, 0.7f}, 0.7), (std::vector<int>{1, 2}));
  EXPECT_EQ(box_nms(boxes, {0.9f, 0.5f, 0.7f, 0.7f}, 0.7), (std::vector<int>{0, 2}));
  // IoU exactly at the threshold does not suppress (torchvision: IoU > threshold).
  const std::vector<Box> half = {{0, 0, 10, 10}, {0, 0, 10, 5}};
  EXPECT_EQ(box_nms(half, {1.f, 0.5f}, 0.5), (std::vector<int>{0, 1}));
  EXPECT_EQ(box_nms(half, {1.f, 0.5f}, 0.49), (std::vector<int>{0}));
  // Deterministic under repetition.
  for (int r = 0; r < 3; ++r) EXPECT_EQ(box_nms(boxes, {0.7f, 0.7f, 0.7f, 0.7f}, 0.7), (std::vector<int>{0, 2}));
  cv::Mat m = cv::Mat::zeros(8, 8, CV_8UC1);
  EXPECT_EQ(mask_box(m), Box{});
  m.at<uint8_t>(2, 3) = 255, m.at<uint8_t>(5, 6) = 255;
  EXPECT_EQ(mask_box(m), (Box{3, 2, 6, 5}));
}

TEST(SamFilters, ContainmentNmsKeepsTheWhole) {
  cv::Mat whole = cv::Mat::zeros(20, 20, CV_8UC1), part = whole.clone(), other = whole.clone();
  whole(cv::Rect(2, 2, 12, 12)) = 255;
  part(cv::Rect(3, 3, 4, 4)) = 255;     // inside the whole
  other(cv::Rect(10, 10, 8, 8)) = 255;  // 16 of 64 pixels inside the whole
  const std::vector<cv::Mat> masks = {part, whole, other};
  EXPECT_EQ(containment_nms(masks, {1, 0, 2}, 0.7, 0.8), (std::vector<int>{1, 2}));
  // Visited part first, the whole is no part of it (it is larger): both stay.
  EXPECT_EQ(containment_nms(masks, {0, 1, 2}, 0.7, 0.8), (std::vector<int>{0, 1, 2}));
  // A lower containment threshold drops `other` too (25 % inside).
  EXPECT_EQ(containment_nms(masks, {1, 0, 2}, 0.7, 0.2), (std::vector<int>{1}));
}

TEST(SamPostprocess, RemoveSmallRegions) {
  cv::Mat m = cv::Mat::zeros(20, 20, CV_8UC1);
  m(cv::Rect(2, 2, 10, 10)) = 255;
  m.at<uint8_t>(6, 6) = 0;          // a one-pixel hole
  m(cv::Rect(16, 16, 2, 2)) = 255;  // a 4-pixel island
  cv::Mat holes = m.clone();
  EXPECT_TRUE(remove_small_regions(holes, 5, RegionMode::holes));
  EXPECT_EQ(holes.at<uint8_t>(6, 6), 255);
  EXPECT_EQ(cv::countNonZero(holes), 104);
  cv::Mat islands = m.clone();
  EXPECT_TRUE(remove_small_regions(islands, 5, RegionMode::islands));
  EXPECT_EQ(islands.at<uint8_t>(16, 16), 0);
  EXPECT_EQ(cv::countNonZero(islands), 99);
  // Nothing below the threshold: unchanged.
  cv::Mat same = m.clone();
  EXPECT_FALSE(remove_small_regions(same, 1, RegionMode::islands));
  EXPECT_EQ(cv::countNonZero(same != m), 0);
  // Every island small: the largest stays.
  cv::Mat tiny = cv::Mat::zeros(10, 10, CV_8UC1);
  tiny(cv::Rect(0, 0, 2, 2)) = 255, tiny.at<uint8_t>(8, 8) = 255;
  EXPECT_TRUE(remove_small_regions(tiny, 50, RegionMode::islands));
  EXPECT_EQ(cv::countNonZero(tiny), 4);
  EXPECT_EQ(tiny.at<uint8_t>(8, 8), 0);
}

TEST(SamPostprocess, DepthCutSplitsAtAStep) {
  // A mask over a depth step: left 1000 mm, right 1500 mm, an invalid rim column at x = 10.
  cv::Mat depth(12, 20, CV_16UC1, cv::Scalar(1000));
  depth(cv::Rect(11, 0, 9, 12)) = 1500;
  depth(cv::Rect(10, 0, 1, 12)) = 0;
  cv::Mat mask = cv::Mat::zeros(12, 20, CV_8UC1);
  mask(cv::Rect(4, 2, 14, 8)) = 255;  // x 4..17: 6 left columns, the rim, 7 right columns
  cv::Mat right = mask.clone();
  EXPECT_TRUE(cut_at_depth_edges(right, depth, {15, 5}));
  EXPECT_EQ(right.at<uint8_t>(5, 5), 0);
  EXPECT_EQ(right.at<uint8_t>(5, 15), 255);
  EXPECT_EQ(right.at<uint8_t>(5, 10), 255);  // the rim joins the kept side
  EXPECT_EQ(cv::countNonZero(right), 8 * 8);
  cv::Mat left = mask.clone();
  EXPECT_TRUE(cut_at_depth_edges(left, depth, {5, 5}));
  EXPECT_EQ(cv::countNonZero(left), 7 * 8);
  // Seed outside the mask: the largest side (the right one) stays.
  cv::Mat largest = mask.clone();
  EXPECT_TRUE(cut_at_depth_edges(largest, depth, {0, 0}));
  EXPECT_EQ(largest.at<uint8_t>(5, 15), 255);
  EXPECT_EQ(largest.at<uint8_t>(5, 5), 0);
  // A step below the threshold (1000 → 1020 mm, no rim) does not cut.
  cv::Mat flat(12, 20, CV_16UC1, cv::Scalar(1000));
  flat(cv::Rect(10, 0, 10, 12)) = 1020;
  cv::Mat whole = mask.clone();
  EXPECT_FALSE(cut_at_depth_edges(whole, flat, {5, 5}));
  EXPECT_EQ(cv::countNonZero(whole), 14 * 8);
}

// A tiny model frame where upsampling is the identity: L = S = W = H = 16.
constexpr int N = 16;

void paint(std::vector<float>& logits, int p, int k, cv::Rect r, float in, float out) {
  float* l = logits.data() + (size_t(p) * 3 + k) * N * N;
  for (int y = 0; y < N; ++y)
    for (int x = 0; x < N; ++x) l[y * N + x] = r.contains({x, y}) ? in : out;
}

DecoderOutputs outputs(int prompts) {
  DecoderOutputs d;
  d.prompts = prompts, d.low_res = N;
  d.logits.assign(size_t(prompts) * 3 * N * N, -10.f);
  d.iou.assign(size_t(prompts) * 3, 0.f);
  for (int p = 0; p < prompts; ++p) d.points.emplace_back(float(p), float(p));
  return d;
}

GeneratorOptions plain(MaskPolicy policy) {
  GeneratorOptions o;
  o.policy = policy;
  o.min_mask_region_area = 0;
  return o;
}

TEST(SamGenerator, IdentityUpsamplingAtEqualSizes) {
  const LogitUpsampler up(ModelFrame(N, N, N), N);
  std::vector<float> l(N * N);
  for (int i = 0; i < N * N; ++i) l[i] = float(i % 7) - 3.f;
  const cv::Mat got = up.logits(l.data());
  for (int i = 0; i < N * N; ++i) ASSERT_FLOAT_EQ(got.at<float>(i / N, i % N), l[i]);
}

TEST(SamGenerator, FiltersOnIouAndStability) {
  DecoderOutputs d = outputs(1);
  paint(d.logits, 0, 0, {2, 2, 6, 6}, 10.f, -10.f), d.iou[0] = 0.95f;  // passes both
  paint(d.logits, 0, 1, {2, 2, 6, 6}, 10.f, -10.f), d.iou[1] = 0.80f;  // fails the IoU filter
  paint(d.logits, 0, 2, {2, 2, 6, 6}, 0.5f, -0.5f), d.iou[2] = 0.95f;  // soft: stability 0
  const auto r = generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::sam));
  EXPECT_EQ(r.stats.candidates, 3);
  EXPECT_EQ(r.stats.passed_iou, 2);
  EXPECT_EQ(r.stats.passed_stability, 1);
  ASSERT_EQ(r.masks.size(), 1u);
  EXPECT_EQ(r.masks[0].output, 0);
  EXPECT_EQ(r.masks[0].area, 36);
  EXPECT_EQ(r.masks[0].box, (Box{2, 2, 7, 7}));
  EXPECT_FLOAT_EQ(r.masks[0].stability, 1.f);
  EXPECT_EQ(r.masks[0].mask.at<uint8_t>(3, 3), 255);
  // Lower thresholds let the others through.
  GeneratorOptions o = plain(MaskPolicy::sam);
  o.pred_iou_thresh = 0.5f, o.stability_score_thresh = 0.f;
  const auto all = generate_masks(d, ModelFrame(N, N, N), o);
  EXPECT_EQ(all.stats.passed_stability, 3);
  EXPECT_EQ(all.stats.after_nms, 1);  // identical boxes: the highest predicted IoU (first of the ties) stays
  EXPECT_EQ(all.masks[0].output, 0);
  d.iou.pop_back();
  EXPECT_THROW(generate_masks(d, ModelFrame(N, N, N)), esam::Error);
}

// Prompt 0: whole (output 2) and a part inside it (output 0); prompt 1: only the part.
DecoderOutputs whole_and_part() {
  DecoderOutputs d = outputs(2);
  paint(d.logits, 0, 0, {3, 3, 4, 4}, 10.f, -10.f), d.iou[0] = 0.97f;
  paint(d.logits, 0, 2, {2, 2, 10, 10}, 10.f, -10.f), d.iou[2] = 0.90f;
  paint(d.logits, 1, 1, {3, 3, 4, 4}, 10.f, -10.f), d.iou[4] = 0.93f;
  return d;
}

TEST(SamGenerator, WholePolicyKeepsTheWholeSamKeepsBoth) {
  const DecoderOutputs d = whole_and_part();
  const auto sam = generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::sam));
  // sam: the part (0.97) first, the duplicate part of prompt 1 suppressed, the whole kept.
  ASSERT_EQ(sam.masks.size(), 2u);
  EXPECT_EQ(sam.masks[0].prompt, 0);
  EXPECT_EQ(sam.masks[0].output, 0);
  EXPECT_EQ(sam.masks[1].output, 2);
  const auto whole = generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::whole));
  EXPECT_EQ(whole.stats.selected, 2);  // one per prompt
  ASSERT_EQ(whole.masks.size(), 1u);
  EXPECT_EQ(whole.masks[0].prompt, 0);
  EXPECT_EQ(whole.masks[0].output, 2);
  EXPECT_EQ(whole.masks[0].area, 100);
  // Deterministic.
  const auto again = generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::sam));
  ASSERT_EQ(again.masks.size(), sam.masks.size());
  for (size_t i = 0; i < sam.masks.size(); ++i)
    EXPECT_EQ(cv::countNonZero(again.masks[i].mask != sam.masks[i].mask), 0);
  EXPECT_EQ(mask_policy("whole"), MaskPolicy::whole);
  EXPECT_THROW(mask_policy("biggest"), esam::Error);
}

TEST(SamGenerator, WholePolicySkipsFrameSizedOutputs) {
  // Prompt 0: output 1 covers the whole frame, output 0 an object; the frame-sized output is no
  // candidate for `whole` (it would contain, and suppress, everything).
  DecoderOutputs d = outputs(1);
  paint(d.logits, 0, 0, {3, 3, 5, 5}, 10.f, -10.f), d.iou[0] = 0.95f;
  paint(d.logits, 0, 1, {0, 0, N, N}, 10.f, -10.f), d.iou[1] = 0.99f;
  const auto r = generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::whole));
  ASSERT_EQ(r.masks.size(), 1u);
  EXPECT_EQ(r.masks[0].output, 0);
  GeneratorOptions o = plain(MaskPolicy::whole);
  o.max_area_fraction = 1.0;
  const auto any = generate_masks(d, ModelFrame(N, N, N), o);
  ASSERT_EQ(any.masks.size(), 1u);
  EXPECT_EQ(any.masks[0].output, 1);
}

TEST(SamGenerator, SmallRegionStepCleansAndPrefersUnchanged) {
  DecoderOutputs d = outputs(2);
  // Prompt 0: a square plus a one-pixel island (changed by the clean-up); prompt 1: the clean square
  // with a lower predicted IoU. Their boxes differ enough to survive the first NMS.
  float* l = d.logits.data();
  paint(d.logits, 0, 0, {2, 2, 8, 8}, 10.f, -10.f), d.iou[0] = 0.99f;
  l[14 * N + 14] = 10.f;
  paint(d.logits, 1, 0, {2, 2, 8, 8}, 10.f, -10.f), d.iou[3] = 0.90f;
  GeneratorOptions o = plain(MaskPolicy::sam);
  o.min_mask_region_area = 4;
  const auto r = generate_masks(d, ModelFrame(N, N, N), o);
  EXPECT_EQ(r.stats.after_nms, 2);
  EXPECT_EQ(r.stats.small_region_changed, 1);
  // After the clean-up both are the same square: the unchanged one (prompt 1) wins the second NMS.
  ASSERT_EQ(r.masks.size(), 1u);
  EXPECT_EQ(r.masks[0].prompt, 1);
  EXPECT_EQ(r.masks[0].area, 64);
  // Without the clean-up both stay.
  EXPECT_EQ(generate_masks(d, ModelFrame(N, N, N), plain(MaskPolicy::sam)).masks.size(), 2u);
}

TEST(SamGenerator, DepthCutOption) {
  DecoderOutputs d = outputs(1);
  paint(d.logits, 0, 0, {2, 2, 12, 6}, 10.f, -10.f), d.iou[0] = 0.95f;
  d.points[0] = {12.f, 4.f};
  cv::Mat depth(N, N, CV_16UC1, cv::Scalar(1000));
  depth(cv::Rect(8, 0, 8, N)) = 2000;
  GeneratorOptions o = plain(MaskPolicy::whole);
  EXPECT_EQ(generate_masks(d, ModelFrame(N, N, N), o, depth).masks[0].area, 72);  // off by default
  o.depth_cut = true;
  const auto r = generate_masks(d, ModelFrame(N, N, N), o, depth);
  EXPECT_EQ(r.stats.depth_cut_changed, 1);
  ASSERT_EQ(r.masks.size(), 1u);
  EXPECT_EQ(r.masks[0].area, 36);  // x 8..13, the side of the prompt point
  EXPECT_EQ(r.masks[0].box, (Box{8, 2, 13, 7}));
  EXPECT_THROW(generate_masks(d, ModelFrame(N, N, N), o), esam::Error);  // no depth given
}

}  // namespace
