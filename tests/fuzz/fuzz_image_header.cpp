// libFuzzer target: an image file through the header check and the guarded reader (io::read_image): the
// PNG / JPEG header parser is the project's own; the pixels go to OpenCV only under the size limit.
#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "fuzz_util.h"
#include "io/image_limits.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = esam::fuzz::scratch() / "image.png";
  esam::fuzz::write_file(path, data, size);
  (void)esam::io::image_header_size(path.string());
  try {
    (void)esam::io::read_image(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const esam::Error&) {
  }
  return 0;
}
