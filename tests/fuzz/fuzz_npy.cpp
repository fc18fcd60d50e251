// libFuzzer target: a .npy file (magic, version, header dict, shape, dtype, data size) through read_npy.
#include "esam/error.h"
#include "fuzz_util.h"
#include "model/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = esam::fuzz::scratch() / "array.npy";
  esam::fuzz::write_file(path, data, size);
  try {
    (void)esam::model::read_npy(path.string());
  } catch (const esam::Error&) {
  }
  return 0;
}
