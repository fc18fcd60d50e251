#pragma once
// Model weights: tensors by official state_dict key (docs/inference.md §10), read from a safetensors file, kept on the
// host as fp32 (or int64 for counters) and uploaded to the device on demand into the context's weights arena.
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "esam/gpu/context.h"
#include "esam/model/config.h"

namespace esam::model {

struct HostTensor {
  std::vector<int64_t> shape;
  std::vector<float> data;  // fp32 values (integer tensors are converted; only num_batches_tracked is integer)
  int64_t numel() const;
};

class Weights {
 public:
  Weights() = default;
  // Reads a safetensors file: header, metadata (format, variant, config) and every tensor. Throws
  // esam::Error naming the file on a missing, truncated or corrupt file, an unknown dtype or bad offsets.
  static Weights load(const std::string& path);
  // Reads any safetensors file the same way, without the format and config checks (the config stays
  // default): for other models' weights, e.g. SAM's (esam/sam/sam_model.h).
  static Weights read(const std::string& path);
  // In-memory weights (tests): tensors by key and a config.
  static Weights from_tensors(ModelConfig config, std::map<std::string, HostTensor> tensors);
  // Writes a safetensors file (all F32 except num_batches_tracked as I64) with the format and config
  // metadata plus `extra` metadata.
  void save(const std::string& path, const std::map<std::string, std::string>& extra = {}) const;

  const ModelConfig& config() const { return config_; }
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  bool has(const std::string& key) const { return tensors_.count(key) != 0; }
  // Throws esam::Error naming the key (and the file) when absent, or when `shape` is given and differs.
  const HostTensor& host(const std::string& key, const std::vector<int64_t>& shape = {}) const;
  // The tensor on the device (uploaded once, cached). `shape` as for host().
  const gpu::Tensor& device(gpu::Context& ctx, const std::string& key, const std::vector<int64_t>& shape = {}) const;
  // Uploads arbitrary derived host data once under a name (e.g. a folded BatchNorm "<bn>#scale").
  const gpu::Tensor& device_derived(gpu::Context& ctx, const std::string& name, const std::vector<int64_t>& shape,
                                    const std::vector<float>& data) const;
  // The same, with the data computed only on the first call: for derivations done on every frame's path.
  const gpu::Tensor& device_derived(gpu::Context& ctx, const std::string& name, const std::vector<int64_t>& shape,
                                    const std::function<std::vector<float>()>& make) const;
  const std::map<std::string, HostTensor>& tensors() const { return tensors_; }
  const std::string& source() const { return source_; }
  // Device bytes of the uploaded tensors (their own arena, freed with the weights).
  uint64_t device_bytes_reserved() const;

 private:
  ModelConfig config_;
  std::map<std::string, std::string> metadata_;
  std::map<std::string, HostTensor> tensors_;
  std::string source_ = "<memory>";
  // The uploaded tensors live in an arena of their own, created at the first upload and released with the
  // weights, so that loading a model again (or another one) on the same device does not accumulate memory.
  // Copies share it.
  mutable std::shared_ptr<gpu::Arena> arena_;
  mutable std::map<std::string, gpu::Tensor> device_;
};

}  // namespace esam::model
