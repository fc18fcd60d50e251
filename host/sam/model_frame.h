#pragma once
// SAM's model frame: an H×W image is resized so its longest side is the model's img_size S (1024) and
// zero-padded at the bottom and right to S×S (segment_anything's ResizeLongestSide).
namespace esam::sam {

struct ModelFrame {
  int width = 0, height = 0;                  // the original image
  int size = 1024;                            // S
  int resized_width = 0, resized_height = 0;  // floor(W·S/max(H,W) + 0.5), likewise for H: the un-padded part

  // Throws esam::Error on a non-positive size.
  ModelFrame(int width, int height, int size = 1024);

  // s = S / max(H, W): the resize scale of the image itself.
  double scale() const;
  // A point in original pixels mapped into the model frame the way SAM's predictor does it
  // (ResizeLongestSide.apply_coords): x · resized_width / W, y · resized_height / H, i.e. per axis with the
  // rounded size. It equals (x·s, y·s) whenever W·s and H·s are integers (640×480 → 1024×768).
  double model_x(double x) const;
  double model_y(double y) const;
};

}  // namespace esam::sam
