// esam synth: a procedural RGB-D scene with exact ground truth and fake-SAM masks (host/synth/).
#include <cstdio>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "esam/error.h"
#include "synth/fake_sam.h"
#include "synth/writer.h"

namespace esam::cli {

namespace {

struct SynthArgs {
  std::string out, preset = "default";
  uint64_t seed = 0;
  std::optional<int> frames;
  std::optional<std::string> size;
  std::optional<double> pose_noise;
  std::optional<int> laps;
  bool force = false;
};

int run_synth(const SynthArgs& a) {
  synth::SynthOptions o = synth::resolve_options(a.preset, {a.frames, a.size, a.pose_noise, a.laps});
  o.out = a.out, o.seed = a.seed, o.force = a.force;
  std::printf("esam synth: seed %llu, preset %s, %d frames at %dx%d, pose noise %.3g m → %s\n",
              (unsigned long long)o.seed, o.preset.c_str(), o.frames, o.width, o.height, o.pose_noise, o.out.c_str());
  std::fflush(stdout);
  const auto sum = synth::write_scene(o, [](const std::string& line) {
    std::printf("%s\n", line.c_str());
    std::fflush(stdout);
  });
  std::printf("esam synth: %d objects, %zu mesh vertices, masks", sum.objects, sum.vertices);
  for (size_t p = 0; p < synth::mask_preset_names().size(); ++p)
    std::printf(" %s %zu", synth::mask_preset_names()[p].c_str(), sum.masks[p]);
  std::printf("; %.1f s\n", sum.seconds);
  return 0;
}

const Command synth_command(30, [](CLI::App& app) -> Command::Run {
  auto a = std::make_shared<SynthArgs>();
  auto* sub = app.add_subcommand("synth", "Write a procedural RGB-D scene with ground truth and fake-SAM masks");
  sub->add_option("--out", a->out, "Output folder (refused when it exists and is not empty, unless --force)")
      ->required();
  sub->add_option("--seed", a->seed, "Scene, trajectory and noise seed (same seed and version → identical files)")
      ->required();
  sub->add_option("--preset", a->preset,
                  "small (320x240, 8 frames), default (640x480, 60 frames) or fast (jerky, more dropout)");
  sub->add_option("--frames", a->frames, "Number of frames (overrides the preset)");
  sub->add_option("--size", a->size, "Image size WxH (intrinsics scaled from ScanNet's 640x480)");
  sub->add_option("--pose-noise", a->pose_noise, "Drift of the input poses in metres (true poses stay in gt/pose)");
  sub->add_option("--laps", a->laps,
                  "Walk the trajectory N times, back and forth (a long stream revisiting the room; default 1)");
  sub->add_flag("--force", a->force, "Replace the generator's entries in a non-empty --out");
  return [a] { return run_synth(*a); };
});

}  // namespace

}  // namespace esam::cli
