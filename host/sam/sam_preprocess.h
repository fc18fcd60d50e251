#pragma once
// SAM's input preprocessing: resize so the longer side is the model's img_size (sizes rounded), normalise
// with SAM's pixel mean and std, zero-pad at the bottom and right, channels first.
#include <cstdint>
#include <vector>

namespace esam::sam {

struct SamInput {
  int width = 0, height = 0;         // the original image
  int resized_w = 0, resized_h = 0;  // inside the img_size × img_size input
  int size = 0;                      // img_size
  std::vector<float> chw;            // [3, size, size]
  // Scale factors from original pixels to the model frame, per axis (SAM's apply_coords).
  float sx() const { return float(resized_w) / float(width); }
  float sy() const { return float(resized_h) / float(height); }
};

// rgb: width × height × 3 uint8, RGB. Bilinear resize (OpenCV INTER_LINEAR on the 8-bit image, as SAM
// resizes an 8-bit PIL image). Throws esam::Error on an empty image, one smaller than 8 × 8 pixels or
// larger than 16384 pixels on a side.
SamInput preprocess_for_sam(const uint8_t* rgb, int width, int height, int img_size);

}  // namespace esam::sam
