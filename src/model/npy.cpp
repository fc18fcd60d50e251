// .npy reader/writer: a magic string, a version, a Python-dict header, then raw data.
#include "model/npy.h"

#include <cstring>
#include <fstream>
#include <limits>
#include <regex>

#include "esam/error.h"

namespace esam::model {

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (auto d : shape) n *= d;
  return n;
}

namespace {

size_t item_size(const std::string& d) {
  if (d == "f4" || d == "i4" || d == "u4") return 4;
  if (d == "f8" || d == "i8" || d == "u8") return 8;
  if (d == "u1" || d == "i1" || d == "b1") return 1;
  if (d == "i2" || d == "u2" || d == "f2") return 2;
  return 0;
}

template <class T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

double value_at(const NpyArray& a, int64_t i) {
  const uint8_t* p = a.bytes.data() + i * item_size(a.dtype);
  const std::string& d = a.dtype;
  if (d == "f4") return load<float>(p);
  if (d == "f8") return load<double>(p);
  if (d == "i4") return load<int32_t>(p);
  if (d == "u4") return load<uint32_t>(p);
  if (d == "i8") return double(load<int64_t>(p));
  if (d == "u8") return double(load<uint64_t>(p));
  if (d == "i2") return load<int16_t>(p);
  if (d == "u2") return load<uint16_t>(p);
  if (d == "i1") return load<int8_t>(p);
  return *p;  // u1, b1
}

void write_raw(const std::string& path, const char* descr, const void* data, size_t bytes,
               const std::vector<int64_t>& shape) {
  std::string dims;
  for (size_t i = 0; i < shape.size(); ++i)
    dims += std::to_string(shape[i]) + (shape.size() == 1 || i + 1 < shape.size() ? "," : "");
  std::string header = "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': (" + dims + "), }";
  size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::ofstream f(path, std::ios::binary);
  require(bool(f), "write_npy", "cannot create " + path);
  uint16_t len = uint16_t(header.size());
  f.write("\x93NUMPY\x01\x00", 8);
  f.write(reinterpret_cast<const char*>(&len), 2);
  f.write(header.data(), std::streamsize(header.size()));
  f.write(static_cast<const char*>(data), std::streamsize(bytes));
  require(bool(f), "write_npy", "write failed for " + path);
}

size_t count(const std::vector<int64_t>& shape) {
  size_t n = 1;
  for (auto d : shape) n *= size_t(d);
  return n;
}

}  // namespace

std::vector<float> NpyArray::as_f32() const {
  std::vector<float> out(static_cast<size_t>(numel()));
  for (int64_t i = 0; i < numel(); ++i) out[size_t(i)] = float(value_at(*this, i));
  return out;
}

std::vector<int32_t> NpyArray::as_i32() const {
  require(dtype[0] != 'f', "NpyArray::as_i32", "array of dtype " + dtype + " is not integer");
  std::vector<int32_t> out(static_cast<size_t>(numel()));
  for (int64_t i = 0; i < numel(); ++i) {
    double v = value_at(*this, i);
    require(v >= std::numeric_limits<int32_t>::min() && v <= std::numeric_limits<int32_t>::max(), "NpyArray::as_i32",
            "value " + std::to_string(v) + " does not fit int32");
    out[size_t(i)] = int32_t(v);
  }
  return out;
}

NpyArray read_npy(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  require(bool(f), "read_npy", "cannot open " + path);
  std::vector<uint8_t> file((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  auto bad = [&](const std::string& why) { fail("read_npy", path + ": " + why); };
  if (file.size() < 10 || std::memcmp(file.data(), "\x93NUMPY", 6) != 0) bad("not a .npy file");
  uint8_t major = file[6];
  size_t hlen = 0, hstart = 0;
  if (major == 1) {
    hlen = load<uint16_t>(&file[8]);
    hstart = 10;
  } else if (major == 2 || major == 3) {
    if (file.size() < 12) bad("truncated header");
    hlen = load<uint32_t>(&file[8]);
    hstart = 12;
  } else {
    bad("unsupported .npy version " + std::to_string(major));
  }
  if (hstart + hlen > file.size()) bad("truncated header");
  std::string header(file.begin() + long(hstart), file.begin() + long(hstart + hlen));
  std::smatch m;
  if (!std::regex_search(header, m, std::regex("'descr':\\s*'([<>|=])([a-z][0-9])'"))) bad("no dtype in header");
  NpyArray a;
  a.dtype = m[2];
  if (m[1] == ">" && item_size(a.dtype) > 1) bad("big-endian data is not supported");
  if (item_size(a.dtype) == 0) bad("unsupported dtype " + a.dtype);
  if (std::regex_search(header, std::regex("'fortran_order':\\s*True"))) bad("Fortran-order arrays are not supported");
  if (!std::regex_search(header, m, std::regex("'shape':\\s*\\(([^)]*)\\)"))) bad("no shape in header");
  std::string dims = m[1];
  std::regex num("[0-9]+");
  // A product of dimensions that would overflow is refused before it can wrap (a forged header must give an
  // error, not a small size that happens to match the data).
  const size_t have = file.size() - hstart - hlen;
  const uint64_t max_elements = (uint64_t(1) << 60) / item_size(a.dtype);
  uint64_t elements = 1;
  for (auto it = std::sregex_iterator(dims.begin(), dims.end(), num); it != std::sregex_iterator(); ++it) {
    const std::string digits = it->str();
    if (digits.size() > 18) bad("dimension " + digits + " is too large");
    const uint64_t d = std::stoull(digits);
    if (d != 0 && elements != 0 && elements > max_elements / d) bad("shape (" + dims + ") is too large");
    elements *= d;
    a.shape.push_back(int64_t(d));
  }
  const size_t expect = size_t(elements) * item_size(a.dtype);
  if (have != expect) bad("data is " + std::to_string(have) + " bytes, the header says " + std::to_string(expect));
  a.bytes.assign(file.begin() + long(hstart + hlen), file.end());
  return a;
}

void write_npy(const std::string& path, const float* data, const std::vector<int64_t>& shape) {
  write_raw(path, "<f4", data, count(shape) * 4, shape);
}
void write_npy(const std::string& path, const int32_t* data, const std::vector<int64_t>& shape) {
  write_raw(path, "<i4", data, count(shape) * 4, shape);
}
void write_npy(const std::string& path, const uint8_t* data, const std::vector<int64_t>& shape) {
  write_raw(path, "|u1", data, count(shape), shape);
}

}  // namespace esam::model
