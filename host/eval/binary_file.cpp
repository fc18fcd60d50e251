// Whole-file readers for the evaluation inputs (see binary_file.h).
#include "eval/binary_file.h"

#include <bit>
#include <fstream>

#include "esam/error.h"

namespace esam::eval {

// The .bin formats are little-endian; reading them with a memcpy is only right on such a host.
static_assert(std::endian::native == std::endian::little, "the .bin readers assume a little-endian host");

template <class T>
std::vector<T> read_binary_rows(const std::string& path, size_t row_elems) {
  constexpr const char* where = "eval::read_binary_rows";
  std::ifstream in(path, std::ios::binary);
  require(bool(in), where, path + ": cannot open (missing or unreadable)");
  in.seekg(0, std::ios::end);
  const std::streamoff length = in.tellg();
  require(length >= 0, where, path + ": cannot determine the file size");
  in.seekg(0, std::ios::beg);
  const size_t size = size_t(length), row_bytes = row_elems * sizeof(T);
  require(size % row_bytes == 0, where,
          path + ": " + std::to_string(size) + " bytes is not a multiple of the row size " + std::to_string(row_bytes) +
              " (" + std::to_string(row_elems) + " × " + std::to_string(sizeof(T)) + "-byte values)");
  std::vector<T> out(size / sizeof(T));
  in.read(reinterpret_cast<char*>(out.data()), std::streamsize(size));
  require(size_t(in.gcount()) == size, where, path + ": read error");
  return out;
}

template std::vector<float> read_binary_rows<float>(const std::string&, size_t);
template std::vector<int64_t> read_binary_rows<int64_t>(const std::string&, size_t);
template std::vector<uint32_t> read_binary_rows<uint32_t>(const std::string&, size_t);

nlohmann::json read_json_file(const std::string& path) {
  constexpr const char* where = "eval::read_json_file";
  std::ifstream in(path);
  require(bool(in), where, path + ": cannot open (missing or unreadable)");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    fail(where, path + ": not valid JSON (" + e.what() + ")");
  }
}

int64_t json_integer(const nlohmann::json& j, int64_t lo, int64_t hi, const std::string& what) {
  constexpr const char* where = "eval::json_integer";
  require(j.is_number_integer(), where, what + " is not an integer (got " + j.dump() + ")");
  // Unsigned values above INT64_MAX cannot be in range of any caller.
  if (j.is_number_unsigned() && j.get<uint64_t>() > uint64_t(INT64_MAX)) fail(where, what + " is out of range");
  const int64_t v = j.get<int64_t>();
  require(
      v >= lo && v <= hi, where,
      what + " = " + std::to_string(v) + " is out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return v;
}

}  // namespace esam::eval
