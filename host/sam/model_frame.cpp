#include "sam/model_frame.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "esam/error.h"

namespace esam::sam {

ModelFrame::ModelFrame(int w, int h, int s) : width(w), height(h), size(s) {
  require(
      w > 0 && h > 0 && s > 0, "sam::ModelFrame",
      "sizes must be positive (got " + std::to_string(w) + "x" + std::to_string(h) + ", S " + std::to_string(s) + ")");
  const double k = double(s) / std::max(w, h);
  resized_width = int(std::floor(w * k + 0.5));
  resized_height = int(std::floor(h * k + 0.5));
}

double ModelFrame::scale() const { return double(size) / std::max(width, height); }
double ModelFrame::model_x(double x) const { return x * resized_width / width; }
double ModelFrame::model_y(double y) const { return y * resized_height / height; }

}  // namespace esam::sam
