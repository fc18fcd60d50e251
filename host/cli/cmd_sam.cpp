// esam sam: SAM's automatic masks for images or a whole recording, written in the mask-folder layout
// that `esam run --masks DIR` and `esam eval --masks DIR` read, with an overlay picture per image.
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "cli/commands.h"
#include "cli/sam_options.h"
#include "esam/error.h"
#include "io/image_limits.h"
#include "io/sequence.h"
#include "output/atomic_file.h"
#include "sam/sam_auto_masks.h"

namespace esam::cli {

namespace fs = std::filesystem;

namespace {

struct SamArgs {
  std::vector<std::string> inputs;
  std::vector<std::string> variants;  // policy[+cut] each, written to OUT/<variant>/ from one decode
  std::string out, dump;
  size_t every = 1, max_frames = 0;
  SamCliOptions sam;
};

// Colour overlay: masks painted largest first (so smaller ones stay visible), prompts as dots.
cv::Mat overlay(const io::RgbdImages& img, const sam::SamAutoResult& r) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  cv::Mat paint = bgr.clone();
  std::vector<size_t> order(r.generated.masks.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return r.generated.masks[a].area > r.generated.masks[b].area; });
  for (size_t k : order) {
    const uint32_t h = uint32_t(k) * 2654435761u;
    const cv::Scalar c(60 + (h & 0xff) % 196, 60 + ((h >> 8) & 0xff) % 196, 60 + ((h >> 16) & 0xff) % 196);
    paint.setTo(c, r.generated.masks[k].mask);
  }
  cv::Mat out;
  cv::addWeighted(bgr, 0.45, paint, 0.55, 0.0, out);
  for (const auto& m : r.generated.masks) {
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(m.mask.clone(), contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    cv::drawContours(out, contours, -1, cv::Scalar(255, 255, 255), 1);
  }
  for (const auto& p : r.prompts) cv::circle(out, cv::Point(int(p.x), int(p.y)), 2, cv::Scalar(0, 0, 255), -1);
  return out;
}

// Writes DIR/<stem>/<k>.png (k in the generator's order), DIR/overlays/<stem>.png and DIR/<stem>.json.
void write_masks(const fs::path& out, const std::string& stem, const io::RgbdImages& img, const sam::SamAutoResult& r) {
  const fs::path dir = out / stem, tmp = out / (stem + ".partial");
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  nlohmann::json masks = nlohmann::json::array();
  for (size_t k = 0; k < r.generated.masks.size(); ++k) {
    const auto& m = r.generated.masks[k];
    require(cv::imwrite((tmp / (std::to_string(k) + ".png")).string(), m.mask), "esam sam",
            "cannot write " + (tmp / (std::to_string(k) + ".png")).string());
    masks.push_back({{"file", stem + "/" + std::to_string(k) + ".png"},
                     {"prompt", m.prompt},
                     {"output", m.output},
                     {"predicted_iou", m.predicted_iou},
                     {"stability", m.stability},
                     {"area", m.area}});
  }
  fs::remove_all(dir);
  fs::rename(tmp, dir);                      // the frame's folder appears complete or not at all
  fs::create_directories(out / "overlays");  // a folder: the mask folder's layout stays detectable
  const std::string pic = (out / "overlays" / (stem + ".png")).string();
  require(cv::imwrite(pic, overlay(img, r)), "esam sam", "cannot write " + pic);
  nlohmann::json prompts = nlohmann::json::array();
  for (const auto& p : r.prompts) prompts.push_back({p.x, p.y});
  const auto& s = r.generated.stats;
  nlohmann::json j = {{"masks", masks},
                      {"prompts", prompts},
                      {"stats",
                       {{"candidates", s.candidates},
                        {"passed_iou", s.passed_iou},
                        {"passed_stability", s.passed_stability},
                        {"selected", s.selected},
                        {"after_nms", s.after_nms},
                        {"kept", s.kept}}},
                      {"ms",
                       {{"preprocess", r.preprocess_ms},
                        {"prompts", r.prompts_ms},
                        {"encoder", r.encoder_ms},
                        {"decoder", r.decoder_ms},
                        {"generator", r.generator_ms}}}};
  output::write_file_atomic((out / (stem + ".json")).string(), j.dump(1) + "\n");
}

// A --variants entry: POLICY[+cut][@STABILITY], e.g. whole, sam+cut, whole@0.85.
sam::GeneratorOptions parse_variant(const std::string& v, sam::GeneratorOptions g) {
  const std::string bad = "'" + v + "': a variant is POLICY[+cut][@STABILITY], e.g. whole, sam+cut, whole@0.85";
  std::string rest = v;
  const size_t at = rest.find('@');
  if (at != std::string::npos) {
    try {
      size_t used = 0;
      g.stability_score_thresh = std::stof(rest.substr(at + 1), &used);
      require(used == rest.size() - at - 1 && g.stability_score_thresh >= 0.f && g.stability_score_thresh <= 1.f,
              "--variants", bad);
    } catch (const std::logic_error&) {
      fail("--variants", bad);
    }
    rest = rest.substr(0, at);
  }
  const size_t plus = rest.find('+');
  g.policy = sam::mask_policy(rest.substr(0, plus));
  g.depth_cut = false;
  if (plus != std::string::npos) {
    require(rest.substr(plus + 1) == "cut", "--variants", bad);
    g.depth_cut = true;
  }
  return g;
}

io::RgbdImages read_image(const std::string& path, const std::string& depth) {
  cv::Mat bgr = io::read_image(path, cv::IMREAD_COLOR);
  require(!bgr.empty(), "esam sam", "cannot read the image " + path + " (missing, empty or not an image)");
  io::RgbdImages img;
  img.width = bgr.cols;
  img.height = bgr.rows;
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  img.rgb.assign(rgb.data, rgb.data + rgb.total() * 3);
  if (!depth.empty()) {
    cv::Mat d = io::read_image(depth, cv::IMREAD_UNCHANGED);
    require(!d.empty() && d.type() == CV_16UC1, "esam sam", depth + ": depth must be a 16-bit single-channel PNG");
    require(d.cols == img.width && d.rows == img.height, "esam sam", depth + ": depth and colour sizes differ");
    img.depth.assign(d.ptr<uint16_t>(), d.ptr<uint16_t>() + d.total());
  }
  return img;
}

int run_sam(SamArgs& a) {
  require(!a.out.empty(), "esam sam", "--out DIR is required");
  require(!a.inputs.empty(), "esam sam", "give an image, image + --depth, or a recording folder");
  sam::SamAutoOptions o = a.sam.resolve();
  const std::string weights = a.sam.weights_path();
  gpu::Context ctx(gpu::ContextOptions::from_env());
  // Images without depth can only take grid prompts.
  struct Job {
    std::string stem;
    std::function<io::RgbdImages()> read;
  };
  std::vector<Job> jobs;
  double depth_scale = 1e-3;
  std::optional<io::Sequence> seq;
  if (a.inputs.size() == 1 && fs::is_directory(a.inputs[0])) {
    io::SequenceOptions so;
    so.every = a.every;
    so.max_frames = a.max_frames;
    seq = io::open_sequence(a.inputs[0], so);
    depth_scale = seq->depth_scale;
    for (const auto& f : seq->frames) jobs.push_back({f.name, [f] { return io::read_images(f); }});
  } else {
    for (const auto& in : a.inputs) {
      std::string image = in, depth;
      const size_t comma = in.find(',');
      if (comma != std::string::npos) image = in.substr(0, comma), depth = in.substr(comma + 1);
      if (depth.empty() && (o.prompts == sam::PromptMode::segments || o.generator.depth_cut)) {
        std::fprintf(stderr,
                     "esam sam: %s has no depth image (IMAGE,DEPTH.png): a %dx%d grid of prompts, no depth cut\n",
                     image.c_str(), o.generator.points_per_side, o.generator.points_per_side);
        o.prompts = sam::PromptMode::grid;
        o.generator.depth_cut = false;
      }
      jobs.push_back({fs::path(image).stem().string(), [image, depth] { return read_image(image, depth); }});
    }
  }
  require(!jobs.empty(), "esam sam", "no frames to segment");
  if (!a.dump.empty()) o.dump_dir = a.dump;
  // Generator settings to apply to every decode: the flags' one, or each --variants entry.
  struct Variant {
    std::string name;
    sam::GeneratorOptions options;
    fs::path dir;
    size_t masks = 0;
  };
  std::vector<Variant> variants;
  if (a.variants.empty()) {
    variants.push_back({"", o.generator, fs::path(a.out)});
  } else {
    for (const auto& v : a.variants) variants.push_back({v, parse_variant(v, o.generator), fs::path(a.out) / v});
  }
  sam::SamAutoMasks gen(ctx, weights, o);
  for (auto& v : variants) fs::create_directories(v.dir);
  std::fprintf(stderr, "esam sam: %zu image(s), %s, weights %s, device %s\n", jobs.size(), gen.describe().c_str(),
               weights.c_str(), ctx.caps().name.c_str());
  double device_ms = 0;
  for (size_t i = 0; i < jobs.size(); ++i) {
    const io::RgbdImages img = jobs[i].read();
    const sam::SamDecoded d = gen.decode(img, depth_scale);
    device_ms += d.times.total_ms();
    for (auto& v : variants) {
      const sam::SamAutoResult r = gen.generate(d, v.options);
      write_masks(v.dir, jobs[i].stem, img, r);
      v.masks += r.generated.masks.size();
      std::fprintf(stderr, "[%zu/%zu] %s%s%s: %zu prompts, %s; encoder %.0f ms, decoder %.0f ms, generator %.0f ms\n",
                   i + 1, jobs.size(), jobs[i].stem.c_str(), v.name.empty() ? "" : " ", v.name.c_str(),
                   r.prompts.size(), sam::format_stats(r.generated.stats, v.options.policy).c_str(), r.encoder_ms,
                   r.decoder_ms, r.generator_ms);
    }
  }
  for (const auto& v : variants)
    std::printf(
        "esam sam: %s%zu masks in %zu image(s); masks in %s (esam run --masks %s), overlays "
        "%s/overlays/\n",
        v.name.empty() ? "" : (v.name + ": ").c_str(), v.masks, jobs.size(), v.dir.c_str(), v.dir.c_str(),
        v.dir.c_str());
  std::printf("esam sam: %.2f s per image up to the generator (preprocessing, prompts, encoder, decoder)\n",
              device_ms / 1000.0 / double(jobs.size()));
  return 0;
}

const Command sam_command(35, [](CLI::App& app) -> Command::Run {
  auto a = std::make_shared<SamArgs>();
  auto* sub = app.add_subcommand(
      "sam", "SAM's automatic masks (MobileSAM encoder + SAM decoder on Vulkan) for images or a recording");
  sub->add_option("input", a->inputs, "IMAGE[,DEPTH.png] ... or one recording folder")->required();
  sub->add_option("--out", a->out, "Output mask folder (binary layout: DIR/<frame>/<k>.png)")->required();
  sub->add_option(
      "--dump", a->dump,
      "Write input.npy, image_embedding.npy, prompts.npy, low_res_logits.npy, iou_predictions.npy (last image)");
  sub->add_option("--every", a->every, "Recording: every n-th frame");
  sub->add_option("--max-frames", a->max_frames, "Recording: at most this many frames");
  sub->add_option("--variants", a->variants,
                  "Several selections from one decode, each into OUT/<variant>/: POLICY[+cut][@STABILITY] (depth cut, "
                  "stability threshold), e.g. whole,sam,whole+cut,whole@0.85")
      ->delimiter(',');
  a->sam.add_to(*sub);
  return [a] { return run_sam(*a); };
});

}  // namespace

}  // namespace esam::cli
