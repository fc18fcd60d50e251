#include <filesystem>

#include "esam/error.h"
#include "pipeline/mask_files.h"
#include "pipeline/mask_source.h"
#include "pipeline/segmenter.h"

namespace fs = std::filesystem;

namespace esam::pipeline {

namespace {

// True when `dir` is a mask folder that has an entry for the first frame of `seq`.
bool holds_masks_for(const fs::path& dir, const io::Sequence& seq) {
  if (!fs::is_directory(dir) || seq.frames.empty()) return false;
  const std::string stem = seq.frames.front().name;
  return fs::is_regular_file(dir / (stem + ".png")) || fs::is_directory(dir / stem);
}

}  // namespace

std::unique_ptr<MaskSource> open_mask_source(const std::string& spec, const io::Sequence& seq) {
  if (spec == "segmenter") return std::make_unique<SegmenterSource>();
  if (spec == "auto") {
    const fs::path own = fs::path(seq.dir) / "masks";
    if (holds_masks_for(own, seq)) return std::make_unique<MaskFileSource>(own.string());
    return std::make_unique<SegmenterSource>();
  }
  if (!fs::is_directory(spec)) fail(spec, "--masks: not 'auto', 'segmenter' or a mask folder");
  return std::make_unique<MaskFileSource>(spec);
}

}  // namespace esam::pipeline
