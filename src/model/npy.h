#pragma once
// NumPy .npy files (format 1.0/2.0/3.0, little-endian, C order) for stage dumps and test fixtures.
#include <cstdint>
#include <string>
#include <vector>

namespace esam::model {

struct NpyArray {
  std::string dtype;  // numpy descr without byte order: "f4", "i4", "i8", "u1", "f8", "b1"
  std::vector<int64_t> shape;
  std::vector<uint8_t> bytes;  // raw little-endian data
  int64_t numel() const;
  std::vector<float> as_f32() const;    // converts f4/f8/i4/i8/u1/b1
  std::vector<int32_t> as_i32() const;  // converts integer types (and b1); throws on float or overflow
};

// Throws esam::Error naming the file on a missing file, a bad header, big-endian or Fortran order, or a
// size that does not match the header.
NpyArray read_npy(const std::string& path);

void write_npy(const std::string& path, const float* data, const std::vector<int64_t>& shape);
void write_npy(const std::string& path, const int32_t* data, const std::vector<int64_t>& shape);
void write_npy(const std::string& path, const uint8_t* data, const std::vector<int64_t>& shape);

}  // namespace esam::model
