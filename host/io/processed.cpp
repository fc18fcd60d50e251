#include "io/processed.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <bit>
#include <iterator>

#include "esam/error.h"

namespace esam::io {

static_assert(std::endian::native == std::endian::little, "the processed files are little-endian");

namespace {

std::vector<char> read_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) fail(path, "cannot open");
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

// A flat little-endian array of T; the size must be a whole number of `per_row` · sizeof(T) records.
template <class T>
std::vector<T> read_array(const std::string& path, size_t per_row, const char* what) {
  const std::vector<char> bytes = read_bytes(path);
  const size_t record = per_row * sizeof(T);
  if (bytes.size() % record != 0)
    fail(path, "size " + std::to_string(bytes.size()) + " bytes is not a multiple of " + std::to_string(record) + " (" +
                   what + ")");
  std::vector<T> out(bytes.size() / sizeof(T));
  if (!bytes.empty())
    std::memcpy(out.data(), bytes.data(), bytes.size());  // memcpy of null is undefined, even for 0 bytes
  return out;
}

std::vector<int64_t> read_ids(const std::string& path, size_t expected, const char* what) {
  auto ids = read_array<int64_t>(path, 1, what);
  if (ids.size() != expected)
    fail(path, "has " + std::to_string(ids.size()) + " entries but the points file has " + std::to_string(expected) +
                   " points");
  return ids;
}

}  // namespace

ProcessedFrame read_processed_frame(const FrameFiles& f) {
  require(!f.points.empty() && !f.super_points.empty(), "read_processed_frame",
          "frame '" + f.name + "' is not from a processed recording");
  const auto rows = read_array<float>(f.points, 6, "float32 x, y, z, r, g, b per point");
  const size_t n = rows.size() / 6;
  if (n == 0) fail(f.points, "no points");
  ProcessedFrame out;
  out.points.xyz.resize(3 * n);
  out.points.rgb.resize(3 * n);
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) {
      const float p = rows[6 * i + c], col = rows[6 * i + 3 + c];
      if (!std::isfinite(p)) fail(f.points, "non-finite coordinate at point " + std::to_string(i));
      if (!std::isfinite(col)) fail(f.points, "non-finite colour at point " + std::to_string(i));
      out.points.xyz[3 * i + c] = p;
      out.points.rgb[3 * i + c] = col;
    }
  out.superpoints = read_ids(f.super_points, n, "int64 superpoint id per point");
  for (size_t i = 0; i < n; ++i)
    if (out.superpoints[i] < 0)
      fail(f.super_points,
           "negative superpoint id " + std::to_string(out.superpoints[i]) + " at point " + std::to_string(i));
  if (!f.instance_mask.empty()) out.instance = read_ids(f.instance_mask, n, "int64 instance id per point");
  if (!f.semantic_mask.empty()) out.semantic = read_ids(f.semantic_mask, n, "int64 class id per point");
  return out;
}

}  // namespace esam::io
