// libFuzzer target: a run directory as `esam eval` reads it (instances.json, points.bin,
// instance_points.bin, summary.json) through eval::load_run. Four parts ("\n--\n" between them).
#include "esam/error.h"
#include "eval/run_loader.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto parts = esam::fuzz::split_parts(data, size, 4);
  const auto dir = esam::fuzz::scratch() / "run";
  esam::fuzz::write_file(dir / "instances.json", parts[0]);
  esam::fuzz::write_file(dir / "points.bin", parts[1]);
  esam::fuzz::write_file(dir / "instance_points.bin", parts[2]);
  esam::fuzz::write_file(dir / "summary.json", parts[3]);
  try {
    (void)esam::eval::load_run(dir.string());
  } catch (const esam::Error&) {
  }
  return 0;
}
