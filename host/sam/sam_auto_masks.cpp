// SamAutoMasks: one image → SAM's kept masks, with the stage times and the optional .npy dumps.
#include "sam/sam_auto_masks.h"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "esam/error.h"
#include "model/npy.h"
#include "sam/model_frame.h"
#include "sam/sam_preprocess.h"

namespace esam::sam {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }
}  // namespace

PromptMode prompt_mode(const std::string& name) {
  if (name == "grid") return PromptMode::grid;
  if (name == "segments") return PromptMode::segments;
  fail("SAM prompts", "unknown prompt mode '" + name + "' (grid or segments)");
}
const char* prompt_mode_name(PromptMode mode) { return mode == PromptMode::grid ? "grid" : "segments"; }

std::string default_sam_weights() {
  if (const char* env = std::getenv("ESAM_SAM_WEIGHTS")) return env;
  std::vector<fs::path> candidates = {fs::path("models/sam/minisam.safetensors")};
  char exe[4096];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = 0;
    const fs::path dir = fs::path(exe).parent_path();
    candidates.push_back(dir / "../models/sam/minisam.safetensors");      // build/esam in the source tree
    candidates.push_back(dir / "../share/esam/sam/minisam.safetensors");  // an installed tree
  }
  for (const auto& c : candidates)
    if (fs::exists(c)) return fs::weakly_canonical(c).string();
  return "";
}

SamAutoMasks::SamAutoMasks(gpu::Context& ctx, const std::string& weights_path, SamAutoOptions options)
    : options_(std::move(options)) {
  require(!weights_path.empty(), "SAM masks",
          "no SAM weights: install them with tools/fetch_sam.sh (writes models/sam/minisam.safetensors) or pass "
          "--sam-weights FILE");
  SamOptions so;
  so.decoder_batch = options_.decoder_batch;
  model_ = std::make_unique<SamModel>(ctx, SamModel::load_weights(weights_path), so);
}

void SamAutoMasks::set_options(SamAutoOptions options) {
  options_ = std::move(options);
  model_->options().decoder_batch = options_.decoder_batch;
}

std::string SamAutoMasks::describe() const {
  std::string s = std::string("sam (") + mask_policy_name(options_.generator.policy) + " policy, ";
  if (options_.prompts == PromptMode::grid)
    s += std::to_string(options_.generator.points_per_side) + "x" + std::to_string(options_.generator.points_per_side) +
         " grid";
  else
    s += "segment prompts";
  if (options_.generator.depth_cut) s += ", depth cut";
  return s + ")";
}

SamDecoded SamAutoMasks::decode(const io::RgbdImages& images, double depth_scale) {
  const char* where = "SAM masks";
  const int W = images.width, H = images.height;
  require(W > 0 && H > 0 && images.rgb.size() == size_t(W) * size_t(H) * 3, where, "the colour image is empty");
  const bool have_depth = images.depth.size() == size_t(W) * size_t(H);
  require(have_depth || (options_.prompts == PromptMode::grid && !options_.generator.depth_cut), where,
          "segment prompts and the depth cut need the depth image");
  SamDecoded d;
  SamAutoResult& r = d.times;
  auto t = Clock::now();
  const int S = model_->config().img_size;
  const SamInput in = preprocess_for_sam(images.rgb.data(), W, H, S);
  r.preprocess_ms = ms_since(t);

  t = Clock::now();
  if (options_.prompts == PromptMode::grid) {
    r.prompts = grid_prompts(options_.generator.points_per_side, W, H);
  } else {
    const pipeline::MaskSet segments = pipeline::segment_rgbd(images, depth_scale, options_.segmenter);
    for (const auto& p : segment_prompts(segments, options_.segment_prompts)) r.prompts.push_back(p.point);
  }
  r.prompts_ms = ms_since(t);

  model_->encode(in.chw);
  r.encoder_ms = model_->last_times().encoder_ms;
  const ModelFrame frame(W, H, S);
  std::vector<PointPrompt> prompts;
  for (const auto& p : r.prompts)
    prompts.push_back({{float(frame.model_x(p.x)), float(frame.model_y(p.y)), 0.f, 0.f}, {1, -1}});
  const DecodeOutputs dec = model_->decode(prompts);
  r.decoder_ms = model_->last_times().decoder_ms;

  DecoderOutputs& mm = d.outputs;
  mm = multimask_outputs(dec.prompts, dec.side, dec.logits, dec.iou, r.prompts);
  d.width = W;
  d.height = H;
  d.size = S;
  if (have_depth) {
    cv::Mat raw(H, W, CV_16UC1, const_cast<uint16_t*>(images.depth.data()));
    const double to_mm = depth_scale * 1000.0;
    if (std::abs(to_mm - 1.0) < 1e-9)
      d.depth_mm = raw.clone();
    else
      raw.convertTo(d.depth_mm, CV_16UC1, to_mm);
  }

  if (!options_.dump_dir.empty()) {
    fs::create_directories(options_.dump_dir);
    const std::string dd = options_.dump_dir + "/";
    model::write_npy(dd + "input.npy", in.chw.data(), {3, S, S});
    const auto emb = model_->image_embedding();
    const int64_t G = model_->config().embedding_side(), D = model_->config().neck_dim;
    model::write_npy(dd + "image_embedding.npy", emb.data(), {D, G, G});
    std::vector<float> xy;
    for (const auto& p : r.prompts) {
      xy.push_back(p.x);
      xy.push_back(p.y);
    }
    model::write_npy(dd + "prompts.npy", xy.data(), {int64_t(r.prompts.size()), 2});
    model::write_npy(dd + "low_res_logits.npy", mm.logits.data(),
                     {int64_t(mm.prompts), 3, int64_t(mm.low_res), int64_t(mm.low_res)});
    model::write_npy(dd + "iou_predictions.npy", mm.iou.data(), {int64_t(mm.prompts), 3});
  }
  return d;
}

SamAutoResult SamAutoMasks::generate(const SamDecoded& d, const GeneratorOptions& options) const {
  require(!options.depth_cut || !d.depth_mm.empty(), "SAM masks", "the depth cut needs the depth image");
  SamAutoResult r = d.times;
  const auto t = Clock::now();
  r.generated = generate_masks(d.outputs, ModelFrame(d.width, d.height, d.size), options, d.depth_mm);
  r.generator_ms = ms_since(t);
  return r;
}

SamAutoResult SamAutoMasks::run(const io::RgbdImages& images, double depth_scale) {
  return generate(decode(images, depth_scale), options_.generator);
}

SamMaskSource::SamMaskSource(gpu::Context& ctx, const std::string& weights_path, SamAutoOptions options)
    : auto_(ctx, weights_path, std::move(options)) {}

pipeline::MaskSet SamMaskSource::masks_for(const io::Sequence& seq, size_t, const io::RgbdImages& images) {
  last_ = auto_.run(images, seq.depth_scale);
  return last_.generated.mask_set(images.width, images.height);
}

}  // namespace esam::sam
