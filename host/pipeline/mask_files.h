#pragma once
// 2D masks read from files, one set per frame, named after the frame's file stem (FrameFiles::name):
//   label   DIR/<stem>.png: a 16-bit (or 8-bit) single-channel label image, 0 = no mask, every other
//           value one mask (masks do not overlap); masks ordered by label value
//   binary  DIR/<stem>/<k>.png, k = 0, 1, …: one 8-bit binary PNG per mask (non-zero = inside), masks
//           may overlap or nest; an empty folder = no masks (what `esam synth` writes under
//           masks/<preset>/)
#include <string>

#include "pipeline/mask_source.h"

namespace esam::pipeline {

enum class MaskFileLayout { label, binary };

// Detects the layout of a mask folder: sub-folders only → binary, .png files only → label. Throws
// esam::Error naming the folder when it does not exist, is empty, or holds both.
MaskFileLayout detect_mask_layout(const std::string& dir);

// Reads the masks of one frame from `dir` in `layout`, at width × height. When read_images resized the
// frame's colour (color_width × color_height, its file's size; 0 = not resized), masks drawn on the colour
// at that size are resized to width × height with nearest neighbour. Throws esam::Error naming the file
// on a missing file or folder, an unreadable PNG, a wrong pixel type or any other size.
MaskSet read_frame_masks(const std::string& dir, MaskFileLayout layout, const std::string& stem, int width, int height,
                         int color_width = 0, int color_height = 0);

// One mask per distinct label > 0 of a CV_32SC1 label image (labels ≥ 0), in ascending label order; each
// mask CV_8UC1, 255 inside. Shared by label PNGs and label images handed to the library.
MaskSet masks_from_labels(const cv::Mat& labels);

class MaskFileSource : public MaskSource {
 public:
  explicit MaskFileSource(std::string dir);  // detects the layout
  MaskFileSource(std::string dir, MaskFileLayout layout);
  std::string name() const override;
  MaskSet masks_for(const io::Sequence& seq, size_t index, const io::RgbdImages& images) override;
  MaskFileLayout layout() const { return layout_; }

 private:
  std::string dir_;
  MaskFileLayout layout_;
};

}  // namespace esam::pipeline
