// libFuzzer target: the processed layout's per-frame binary files (points, super_points, instance and
// semantic masks) through read_processed_frame. Four parts ("\n--\n" between them), one per file.
#include "esam/error.h"
#include "fuzz_util.h"
#include "io/processed.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parts = esam::fuzz::split_parts(data, size, 4);
  const auto dir = esam::fuzz::scratch() / "processed";
  esam::io::FrameFiles f;
  f.points = (dir / "points.bin").string();
  f.super_points = (dir / "super_points.bin").string();
  f.instance_mask = (dir / "instance_mask.bin").string();
  f.semantic_mask = (dir / "semantic_mask.bin").string();
  esam::fuzz::write_file(f.points, parts[0]);
  esam::fuzz::write_file(f.super_points, parts[1]);
  esam::fuzz::write_file(f.instance_mask, parts[2]);
  esam::fuzz::write_file(f.semantic_mask, parts[3]);
  try {
    (void)esam::io::read_processed_frame(f);
  } catch (const esam::Error&) {
  }
  return 0;
}
