#pragma once
// The SAM mask options shared by `esam sam` and `esam run --masks sam`.
#include <CLI/CLI.hpp>

#include <string>

#include "sam/sam_auto_masks.h"

namespace esam::cli {

struct SamCliOptions {
  std::string weights;               // "" = sam::default_sam_weights()
  std::string policy = "whole";      // sam | whole
  std::string prompts = "segments";  // grid | segments
  int points_per_side = 16;
  bool depth_cut = true;  // images without depth: off
  int batch = 16;
  int max_prompts = 32;
  float pred_iou_thresh = 0.88f, stability_thresh = 0.95f;

  void add_to(CLI::App& app);
  // The options as the library takes them; throws esam::Error on a bad value.
  sam::SamAutoOptions resolve() const;
  std::string weights_path() const;  // weights or the default; "" when none is installed
};

}  // namespace esam::cli
