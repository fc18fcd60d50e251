// libFuzzer target: a safetensors file (header JSON, tensor table, offsets, dtypes, the model config in the
// metadata) through Weights::read and Weights::load (which also checks the format and the config).
#include "esam/error.h"
#include "esam/model/weights.h"
#include "fuzz_util.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto path = esam::fuzz::scratch() / "weights.safetensors";
  esam::fuzz::write_file(path, data, size);
  try {
    const auto w = esam::model::Weights::read(path.string());
    (void)w.tensors().size();
  } catch (const esam::Error&) {
  }
  try {
    const auto w = esam::model::Weights::load(path.string());
    (void)w.config();
  } catch (const esam::Error&) {
  }
  return 0;
}
