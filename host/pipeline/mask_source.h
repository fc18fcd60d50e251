#pragma once
// 2D mask sources behind one interface: per-frame mask files, the built-in classical
// segmenter, the synthetic generator's fake-SAM masks — and later a learned 2D model.
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "io/sequence.h"

namespace esam::pipeline {

// A frame's 2D masks at the colour/depth resolution. Masks may overlap (SAM-style); superpoint
// painting resolves overlaps (docs/inference.md §2.1: largest first, smaller masks win).
struct MaskSet {
  int width = 0, height = 0;
  std::vector<cv::Mat> masks;  // each CV_8UC1, width × height, non-zero = inside
};

class MaskSource {
 public:
  virtual ~MaskSource() = default;
  virtual std::string name() const = 0;
  // The masks of frame `index` of `seq`, whose images are `images`. Throws esam::Error naming the file
  // on a missing or wrong-sized mask file.
  virtual MaskSet masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) = 0;
  // True when masks_for runs work on the Vulkan device: such a source is only called from the thread that
  // drives the device, never from a background preparation thread.
  virtual bool uses_device() const { return false; }
};

// The mask source a user asked for (`esam run --masks SPEC`):
//   "segmenter"  the built-in classical segmenter (pipeline/segmenter.h, default options)
//   "auto"       <seq.dir>/masks when it is a mask folder holding this recording's first frame
//                (pipeline/mask_files.h), the segmenter otherwise; a synthetic scene keeps one folder
//                per preset, so pass e.g. SCENE/masks/fastsam-like explicitly
//   a path       a mask folder (label PNGs or per-frame folders of binary PNGs, detected)
// name() says which was chosen. Throws esam::Error on a path that is no mask folder.
std::unique_ptr<MaskSource> open_mask_source(const std::string& spec, const io::Sequence& seq);

}  // namespace esam::pipeline
