// esam bench sam: SAM's encoder, its batched decoder at several batch sizes and the automatic mask
// generator per frame (grid and segment prompts), with FLOP rates and peak device memory, beside the
// PyTorch reference (tools/reference/bench_sam_reference.py) on the same input in the same run.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "cli/bench_cases.h"
#include "esam/error.h"
#include "model/npy.h"
#include "esam/sam/sam_model.h"
#include "io/sequence.h"
#include "sam/model_frame.h"
#include "sam/prompt_points.h"
#include "sam/sam_auto_masks.h"
#include "sam/sam_preprocess.h"

namespace esam::cli {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

// A frame to segment: livingroom1-micro's first frame when the shared data are beside the source tree,
// else a synthetic RGB-D image of boxes at different depths.
io::RgbdImages bench_frame(int width, int height, std::string& what, double& depth_scale) {
  const fs::path real = fs::path(ESAM_SOURCE_DIR) / ".." / "shared" / "data" / "livingroom1-micro";
  depth_scale = 1e-3;
  if (width >= 640 && fs::exists(real)) {
    const io::Sequence seq = io::open_sequence(real.string());
    what = "livingroom1-micro frame " + seq.frames[0].name;
    depth_scale = seq.depth_scale;
    return io::read_images(seq.frames[0]);
  }
  what = "synthetic " + std::to_string(width) + "x" + std::to_string(height) + " boxes";
  io::RgbdImages img;
  img.width = width;
  img.height = height;
  img.rgb.resize(size_t(width) * height * 3);
  img.depth.resize(size_t(width) * height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      int id = 0;
      if (x > width / 8 && x < width / 2 && y > height / 4 && y < 3 * height / 4) id = 1;
      if (x > 5 * width / 8 && x < 7 * width / 8 && y > height / 8 && y < height / 2) id = 2;
      if (x > width / 2 && x < 3 * width / 4 && y > 5 * height / 8) id = 3;
      const size_t i = size_t(y) * width + x;
      const uint8_t tex = uint8_t(((x / 8 + y / 8) % 2) * 12);
      img.rgb[3 * i + 0] = uint8_t(40 + 60 * id + tex);
      img.rgb[3 * i + 1] = uint8_t(200 - 45 * id + tex);
      img.rgb[3 * i + 2] = uint8_t(90 + 30 * (id % 2) + tex);
      img.depth[i] = uint16_t(3000 - 600 * id);
    }
  return img;
}

nlohmann::json reference(const std::string& weights, const std::vector<float>& input, int S,
                         const std::vector<sam::PointPrompt>& prompts, int batch, int reps) {
  const std::string tool = std::string(ESAM_SOURCE_DIR) + "/tools/reference/bench_sam_reference.py";
  if (!fs::exists(tool) || !fs::exists("/usr/bin/python3")) return {{"error", "reference not found"}};
  const fs::path tmp = fs::temp_directory_path() / ("esam_bench_sam_" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  model::write_npy((tmp / "input.npy").string(), input.data(), {3, S, S});
  std::vector<float> xy;
  for (const auto& p : prompts) xy.insert(xy.end(), {p.xy[0], p.xy[1]});
  model::write_npy((tmp / "prompts.npy").string(), xy.data(), {int64_t(prompts.size()), 2});
  const std::string out = (tmp / "ref.json").string();
  const std::string cmd = "/usr/bin/python3 '" + tool + "' --weights '" + weights + "' --input '" +
                          (tmp / "input.npy").string() + "' --prompts '" + (tmp / "prompts.npy").string() +
                          "' --batch " + std::to_string(batch) + " --reps " + std::to_string(reps) + " --json '" + out +
                          "'";
  std::printf("running the PyTorch reference on the CPU ...\n");
  std::fflush(stdout);
  nlohmann::json j = run_json_tool(cmd, out, (tmp / "ref.log").string(), "bench_sam_reference.py");
  fs::remove_all(tmp);
  return j;
}

}  // namespace

nlohmann::json bench_sam(gpu::Context& ctx, const BenchOptions& o) {
  std::string weights = o.sam_weights;
  if (weights.empty() && !o.quick) weights = sam::default_sam_weights();
  if (weights.empty())
    weights = (fs::path(ESAM_SOURCE_DIR) / "tests" / "fixtures" / "sam_tiny" / "weights.safetensors").string();
  if (!fs::exists(weights)) {
    std::printf("\nsam: skipped (no SAM weights: run tools/fetch_sam.sh or pass --sam-weights)\n");
    return {{"skipped", "no SAM weights"}};
  }
  const int reps = o.quick ? 1 : std::max(1, std::min(o.reps, 3));
  // One model for every case: the generator cases reuse its device weights.
  sam::SamAutoMasks auto_masks(ctx, weights);
  sam::SamModel& net = auto_masks.model();
  const sam::SamConfig& cfg = net.config();
  const int S = cfg.img_size;
  const bool small_model = S < 1024;
  std::printf("\nsam: %s (img_size %d, embedding %dx%d)\n", weights.c_str(), S, cfg.embedding_side(),
              cfg.embedding_side());
  double depth_scale = 1e-3;
  std::string frame_what;
  const io::RgbdImages img = bench_frame(small_model ? 160 : 640, small_model ? 120 : 480, frame_what, depth_scale);
  const sam::SamInput in = sam::preprocess_for_sam(img.rgb.data(), img.width, img.height, S);
  nlohmann::json out = {{"weights", weights}, {"img_size", S}, {"frame", frame_what}};

  // Encoder: the first call also compiles the pipelines.
  double enc_best = 1e300;
  for (int r = 0; r < reps + 1; ++r) {
    net.encode(in.chw);
    if (r > 0) enc_best = std::min(enc_best, net.last_times().encoder_ms);
  }
  const double enc_gf = net.encoder_flops() * 1e-9;
  std::printf("%-34s %10.1f ms %8.1f GFLOP %8.1f GFLOP/s\n", "encoder (1 image)", enc_best, enc_gf,
              enc_gf / (enc_best * 1e-3));
  out["encoder"] = {{"ms", enc_best}, {"gflop", enc_gf}, {"gflops", enc_gf / (enc_best * 1e-3)}};

  // Decoder: single clicks on a grid, per prompt at each batch size (64 prompts decoded per repetition).
  const sam::ModelFrame frame(img.width, img.height, S);
  std::vector<sam::PointPrompt> prompts;
  for (const auto& p : sam::grid_prompts(8, img.width, img.height))
    prompts.push_back({{float(frame.model_x(p.x)), float(frame.model_y(p.y)), 0.f, 0.f}, {1, -1}});
  const double dec_gf = net.decoder_flops_per_prompt(2) * 1e-9;
  nlohmann::json dec = nlohmann::json::array();
  for (int batch : {1, 16, 64}) {
    const int n = o.quick ? std::min(batch, 4) : (batch == 1 ? 8 : 64);
    std::vector<sam::PointPrompt> ps(prompts.begin(), prompts.begin() + n);
    net.options().decoder_batch = batch;
    double best = 1e300;
    int ran = batch;
    for (int r = 0; r < reps + 1; ++r) {
      net.decode(ps);
      ran = net.last_times().batch;
      if (r > 0 || batch > 1) best = std::min(best, net.last_times().decoder_ms / n);
      net.encode(in.chw);  // resets the decoder's clock
    }
    char label[64];
    if (ran < batch)
      std::snprintf(label, sizeof label, "decoder per prompt, batch %d (%d)", batch, ran);
    else
      std::snprintf(label, sizeof label, "decoder per prompt, batch %d", batch);
    std::printf("%-34s %10.1f ms %8.2f GFLOP %8.1f GFLOP/s\n", label, best, dec_gf, dec_gf / (best * 1e-3));
    dec.push_back({{"batch", batch},
                   {"batch_run", ran},
                   {"prompts", n},
                   {"ms_per_prompt", best},
                   {"gflop_per_prompt", dec_gf},
                   {"gflops", dec_gf / (best * 1e-3)}});
  }
  out["decoder"] = dec;
  out["decoder_note"] = "GFLOP per prompt counts the unbatched work; a batch shares layer 0's image projections";

  // The automatic mask generator on one frame, both prompt modes.
  nlohmann::json gen = nlohmann::json::array();
  for (auto mode : {sam::PromptMode::grid, sam::PromptMode::segments}) {
    sam::SamAutoOptions ao;  // the defaults (batch included), with this prompt mode
    ao.prompts = mode;
    ao.generator.points_per_side = o.quick ? 4 : 16;
    auto_masks.set_options(ao);
    auto_masks.run(img, depth_scale);  // compiles nothing new, but warms the caches
    const sam::SamAutoResult r = auto_masks.run(img, depth_scale);
    char label[64];
    std::snprintf(label, sizeof label, "generator, %s (%zu prompts)",
                  mode == sam::PromptMode::grid ? "16x16 grid" : "segment prompts", r.prompts.size());
    if (o.quick && mode == sam::PromptMode::grid) std::snprintf(label, sizeof label, "generator, 4x4 grid");
    std::printf("%-34s %10.1f ms  (encoder %.0f, decoder %.0f, prompts %.0f, generator %.0f; %zu masks kept)\n", label,
                r.total_ms(), r.encoder_ms, r.decoder_ms, r.prompts_ms, r.generator_ms, r.generated.masks.size());
    gen.push_back({{"prompts_mode", sam::prompt_mode_name(mode)},
                   {"prompts", r.prompts.size()},
                   {"ms", r.total_ms()},
                   {"encoder_ms", r.encoder_ms},
                   {"decoder_ms", r.decoder_ms},
                   {"prompt_ms", r.prompts_ms},
                   {"generator_ms", r.generator_ms},
                   {"masks", r.generated.masks.size()}});
  }
  out["generator"] = gen;
  out["peak_device_bytes"] = net.device_bytes_peak();
  std::printf("peak device memory (batch 64 decode included): %.0f MiB\n", double(net.device_bytes_peak()) / (1 << 20));

  if (!o.quick && !o.no_reference) {
    std::vector<sam::PointPrompt> ps(prompts.begin(), prompts.begin() + 16);
    nlohmann::json ref = reference(weights, in.chw, S, ps, 16, reps);
    out["reference"] = ref;
    if (ref.contains("encoder_ms_best")) {
      const double re = ref["encoder_ms_best"].get<double>(), rd = ref["decoder_ms_per_prompt_best"].get<double>();
      const double vd = dec[1]["ms_per_prompt"].get<double>();
      std::printf(
          "PyTorch reference on the CPU (%d threads): encoder %.1f ms (ESAM-VK %.2fx), decoder %.1f ms per "
          "prompt at batch 16 (ESAM-VK %.2fx)\n",
          ref.value("threads", 0), re, re / enc_best, rd, rd / vd);
      out["speedup_encoder_vs_reference"] = re / enc_best;
      out["speedup_decoder_vs_reference"] = rd / vd;
    } else {
      std::printf("PyTorch reference baseline unavailable: %s\n", ref.value("error", std::string("?")).c_str());
    }
  }
  return out;
}

}  // namespace esam::cli
