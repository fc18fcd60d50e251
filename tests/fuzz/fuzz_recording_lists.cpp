// libFuzzer target: the text files of the recording layouts — esam (intrinsic.txt, pose/<i>.txt), Open3D /
// Redwood (trajectory.log, a camera JSON) and TUM (rgb.txt, depth.txt, groundtruth.txt) — through
// open_sequence. The input is cut into seven parts ("\n--\n" between them), one per file.
#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"
#include "fuzz_util.h"
#include "io/sequence.h"

namespace {

// Two real 4×4 frames, so that the layouts list their images and only the text files vary.
void write_images(const std::filesystem::path& dir) {
  static const cv::Mat depth(4, 4, CV_16UC1, cv::Scalar(1000)), color(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  std::filesystem::create_directories(dir / "color"), std::filesystem::create_directories(dir / "depth");
  for (const char* i : {"0", "1"}) {
    cv::imwrite((dir / "color" / (std::string(i) + ".png")).string(), color);
    cv::imwrite((dir / "depth" / (std::string(i) + ".png")).string(), depth);
  }
}

void open(const std::filesystem::path& dir, const char* format) {
  esam::io::SequenceOptions so;
  so.format = format;
  try {
    const auto seq = esam::io::open_sequence(dir.string(), so);
    (void)seq.frames.size();
  } catch (const esam::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parts = esam::fuzz::split_parts(data, size, 7);
  static const auto esam_dir = esam::fuzz::scratch() / "esam", redwood = esam::fuzz::scratch() / "redwood",
                    tum = esam::fuzz::scratch() / "tum";
  static const bool once = (write_images(esam_dir), write_images(redwood), write_images(tum), true);
  (void)once;
  esam::fuzz::write_file(esam_dir / "intrinsic.txt", parts[0]);
  esam::fuzz::write_file(esam_dir / "pose" / "0.txt", parts[1]);
  esam::fuzz::write_file(esam_dir / "pose" / "1.txt", parts[1]);
  open(esam_dir, "esam");
  esam::fuzz::write_file(redwood / "trajectory.log", parts[2]);
  esam::fuzz::write_file(redwood / "camera.json", parts[3]);
  open(redwood, "redwood");
  esam::fuzz::write_file(tum / "rgb.txt", parts[4]);
  esam::fuzz::write_file(tum / "depth.txt", parts[5]);
  esam::fuzz::write_file(tum / "groundtruth.txt", parts[6]);
  open(tum, "tum");
  return 0;
}
