// Weights from a safetensors file (8-byte little-endian header length, a JSON header naming every
// tensor's dtype, shape and byte range, then the raw data). Everything is checked before it is used:
// a truncated or corrupt file is an error naming the file, never a crash.
#include "esam/model/weights.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "esam/error.h"

namespace esam::model {

int64_t HostTensor::numel() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

namespace {

size_t dtype_bytes(const std::string& d) {
  if (d == "F32" || d == "I32") return 4;
  if (d == "F64" || d == "I64") return 8;
  if (d == "F16") return 2;
  return 0;
}

float half_to_float(uint16_t h) {
  uint32_t sign = uint32_t(h >> 15) << 31, exp = (h >> 10) & 31, man = h & 1023;
  uint32_t bits;
  if (exp == 0) {
    if (man == 0)
      bits = sign;
    else {  // subnormal: normalise
      int e = -1;
      do {
        man <<= 1;
        ++e;
      } while (!(man & 1024));
      bits = sign | uint32_t(127 - 15 - e) << 23 | (man & 1023) << 13;
    }
  } else if (exp == 31)
    bits = sign | 0x7f800000u | man << 13;
  else
    bits = sign | (exp + 127 - 15) << 23 | man << 13;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::vector<float> to_f32(const std::string& dtype, const uint8_t* p, size_t n) {
  std::vector<float> out(n);
  for (size_t i = 0; i < n; ++i) {
    if (dtype == "F32")
      std::memcpy(&out[i], p + 4 * i, 4);
    else if (dtype == "F64") {
      double v;
      std::memcpy(&v, p + 8 * i, 8);
      out[i] = float(v);
    } else if (dtype == "F16") {
      uint16_t h;
      std::memcpy(&h, p + 2 * i, 2);
      out[i] = half_to_float(h);
    } else if (dtype == "I32") {
      int32_t v;
      std::memcpy(&v, p + 4 * i, 4);
      out[i] = float(v);
    } else {
      int64_t v;
      std::memcpy(&v, p + 8 * i, 8);
      out[i] = float(v);
    }
  }
  return out;
}

}  // namespace

Weights Weights::read(const std::string& path) {
  const char* where = "Weights::load";
  require(std::filesystem::is_regular_file(path), where, "weights file not found: " + path);
  std::ifstream f(path, std::ios::binary);
  require(bool(f), where, "cannot open " + path);
  std::vector<uint8_t> file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& why) { fail(where, path + " is not a valid safetensors file: " + why); };
  if (file.size() < 8) bad("shorter than its 8-byte header length");
  uint64_t hlen;
  std::memcpy(&hlen, file.data(), 8);
  if (hlen > file.size() - 8) bad("header length " + std::to_string(hlen) + " exceeds the file size (truncated?)");
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(file.begin() + 8, file.begin() + 8 + long(hlen));
  } catch (const nlohmann::json::exception& e) {
    bad(std::string("header is not JSON (") + e.what() + ")");
  }
  if (!header.is_object()) bad("header is not a JSON object");
  const uint8_t* data = file.data() + 8 + hlen;
  const uint64_t data_size = file.size() - 8 - hlen;

  Weights w;
  w.source_ = path;
  std::vector<std::pair<uint64_t, uint64_t>> ranges;
  for (auto& [key, entry] : header.items()) {
    if (key == "__metadata__") {
      if (!entry.is_object()) bad("__metadata__ is not an object");
      for (auto& [mk, mv] : entry.items()) {
        if (!mv.is_string()) bad("metadata value of \"" + mk + "\" is not a string");
        w.metadata_[mk] = mv.get<std::string>();
      }
      continue;
    }
    if (!entry.is_object() || !entry.contains("dtype") || !entry.contains("shape") || !entry.contains("data_offsets"))
      bad("tensor \"" + key + "\" lacks dtype, shape or data_offsets");
    HostTensor t;
    std::string dtype;
    uint64_t begin = 0, end = 0;
    try {
      dtype = entry["dtype"].get<std::string>();
      t.shape = entry["shape"].get<std::vector<int64_t>>();
      auto off = entry["data_offsets"].get<std::vector<uint64_t>>();
      if (off.size() != 2) bad("tensor \"" + key + "\": data_offsets needs two values");
      begin = off[0];
      end = off[1];
    } catch (const nlohmann::json::exception&) {
      bad("tensor \"" + key + "\" has a malformed entry");
    }
    size_t es = dtype_bytes(dtype);
    if (es == 0) bad("tensor \"" + key + "\" has unsupported dtype " + dtype);
    for (auto d : t.shape)
      if (d < 0) bad("tensor \"" + key + "\" has a negative dimension");
    if (begin > end || end > data_size)
      bad("tensor \"" + key + "\" byte range [" + std::to_string(begin) + ", " + std::to_string(end) +
          ") lies outside the " + std::to_string(data_size) + "-byte data section (truncated?)");
    if (end - begin != uint64_t(t.numel()) * es)
      bad("tensor \"" + key + "\" has " + std::to_string(end - begin) + " bytes for its shape, which needs " +
          std::to_string(uint64_t(t.numel()) * es));
    ranges.push_back({begin, end});
    t.data = to_f32(dtype, data + begin, size_t(t.numel()));
    if (dtype[0] == 'F')
      for (float v : t.data)
        if (!std::isfinite(v)) bad("tensor \"" + key + "\" contains NaN or infinity");
    w.tensors_[key] = std::move(t);
  }
  std::sort(ranges.begin(), ranges.end());
  for (size_t i = 1; i < ranges.size(); ++i)
    if (ranges[i].first < ranges[i - 1].second) bad("two tensors overlap in the data section");
  return w;
}

Weights Weights::load(const std::string& path) {
  const char* where = "Weights::load";
  Weights w = read(path);

  auto fmt = w.metadata_.find("format");
  require(fmt != w.metadata_.end() && fmt->second == "esam-vk-weights", where,
          path +
              ": metadata \"format\" must be \"esam-vk-weights\" (convert official checkpoints with "
              "tools/convert_checkpoint.py)");
  auto cfg = w.metadata_.find("config");
  require(cfg != w.metadata_.end(), where, path + ": metadata has no \"config\"");
  try {
    w.config_ = ModelConfig::from_json(cfg->second);
  } catch (const Error& e) {
    fail(where, path + ": " + e.what());
  }
  return w;
}

Weights Weights::from_tensors(ModelConfig config, std::map<std::string, HostTensor> tensors) {
  Weights w;
  w.config_ = std::move(config);
  for (auto& [k, t] : tensors)
    require(int64_t(t.data.size()) == t.numel(), "Weights::from_tensors", "tensor " + k + " data/shape mismatch");
  w.tensors_ = std::move(tensors);
  return w;
}

const HostTensor& Weights::host(const std::string& key, const std::vector<int64_t>& shape) const {
  auto it = tensors_.find(key);
  require(it != tensors_.end(), "model weights", source_ + " has no tensor \"" + key + "\"");
  if (!shape.empty()) {
    require(it->second.shape == shape, "model weights",
            source_ + ": tensor \"" + key + "\" has shape " + gpu::shape_str(it->second.shape) + ", expected " +
                gpu::shape_str(shape));
  }
  return it->second;
}

uint64_t Weights::device_bytes_reserved() const { return arena_ ? arena_->bytes_reserved() : 0; }

const gpu::Tensor& Weights::device(gpu::Context& ctx, const std::string& key, const std::vector<int64_t>& shape) const {
  const HostTensor& h = host(key, shape);
  auto it = device_.find(key);
  if (it != device_.end()) return it->second;
  gpu::Shape s(h.shape.begin(), h.shape.end());
  if (s.empty()) s = {1};
  if (!arena_) arena_ = std::make_shared<gpu::Arena>(ctx, "weights", gpu::MemoryKind::device, 64ull << 20);
  gpu::Tensor t = arena_->tensor(gpu::DType::f32, s);
  ctx.upload(t, h.data.data(), h.data.size() * sizeof(float));
  return device_[key] = t;
}

const gpu::Tensor& Weights::device_derived(gpu::Context& ctx, const std::string& name,
                                           const std::vector<int64_t>& shape, const std::vector<float>& data) const {
  return device_derived(ctx, name, shape, [&] { return data; });
}

const gpu::Tensor& Weights::device_derived(gpu::Context& ctx, const std::string& name,
                                           const std::vector<int64_t>& shape,
                                           const std::function<std::vector<float>()>& make) const {
  auto it = device_.find(name);
  if (it != device_.end()) return it->second;
  const std::vector<float> data = make();
  gpu::Shape s(shape.begin(), shape.end());
  if (!arena_) arena_ = std::make_shared<gpu::Arena>(ctx, "weights", gpu::MemoryKind::device, 64ull << 20);
  gpu::Tensor t = arena_->tensor(gpu::DType::f32, s);
  require(int64_t(data.size()) == t.numel(), "Weights::device_derived", name + ": data/shape mismatch");
  ctx.upload(t, data.data(), data.size() * sizeof(float));
  return device_[name] = t;
}

void Weights::save(const std::string& path, const std::map<std::string, std::string>& extra) const {
  nlohmann::json header;
  nlohmann::json meta = {{"format", "esam-vk-weights"},
                         {"format_version", "1"},
                         {"variant", config_.variant},
                         {"config", config_.to_json()}};
  for (auto& [k, v] : extra) meta[k] = v;
  header["__metadata__"] = meta;
  std::vector<uint8_t> data;
  for (auto& [key, t] : tensors_) {
    bool integer = key.size() > 20 && key.compare(key.size() - 20, 20, ".num_batches_tracked") == 0;
    size_t begin = data.size();
    for (float v : t.data) {
      if (integer) {
        int64_t i = int64_t(v);
        data.insert(data.end(), reinterpret_cast<uint8_t*>(&i), reinterpret_cast<uint8_t*>(&i) + 8);
      } else {
        data.insert(data.end(), reinterpret_cast<uint8_t*>(&v), reinterpret_cast<uint8_t*>(&v) + 4);
      }
    }
    header[key] = {{"dtype", integer ? "I64" : "F32"}, {"shape", t.shape}, {"data_offsets", {begin, data.size()}}};
  }
  std::string h = header.dump();
  h.append((8 - h.size() % 8) % 8, ' ');
  uint64_t hlen = h.size();
  std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary);
    require(bool(f), "Weights::save", "cannot create " + tmp);
    f.write(reinterpret_cast<const char*>(&hlen), 8);
    f.write(h.data(), std::streamsize(h.size()));
    f.write(reinterpret_cast<const char*>(data.data()), std::streamsize(data.size()));
    require(bool(f), "Weights::save", "write failed for " + tmp);
  }
  std::filesystem::rename(tmp, path);
}

}  // namespace esam::model
