#include "io/image_limits.h"

#include <array>
#include <cstdio>
#include <fstream>

#include <opencv2/imgcodecs.hpp>

#include "esam/error.h"

namespace esam::io {

namespace {

uint32_t big_endian(const unsigned char* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = v << 8 | p[i];
  return v;
}

std::optional<std::pair<int, int>> jpeg_size(std::ifstream& f) {
  // Segments after SOI: FF marker, 2-byte length (including itself); a start-of-frame holds the size.
  for (int segments = 0; segments < 1000 && f; ++segments) {
    int c = f.get();
    while (c == 0xFF) c = f.get();  // fill bytes
    if (c == EOF) return std::nullopt;
    const int marker = c;
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8)) continue;  // no payload
    unsigned char len[2];
    if (!f.read(reinterpret_cast<char*>(len), 2)) return std::nullopt;
    const uint32_t length = big_endian(len, 2);
    if (length < 2) return std::nullopt;
    const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      unsigned char b[5];
      if (!f.read(reinterpret_cast<char*>(b), 5)) return std::nullopt;
      return std::make_pair(int(big_endian(b + 3, 2)), int(big_endian(b + 1, 2)));
    }
    f.seekg(length - 2, std::ios::cur);
  }
  return std::nullopt;
}

std::string megapixels(uint64_t pixels) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1f", double(pixels) / 1e6);
  return buf;
}

void check(const std::string& path, uint64_t w, uint64_t h) {
  if (w * h > kMaxImagePixels)
    fail(path, "the image is " + std::to_string(w) + "x" + std::to_string(h) + " (" + megapixels(w * h) +
                   " megapixels), more than the " + megapixels(kMaxImagePixels) +
                   " megapixels this reader decodes; resize it (RGB-D frames are usually under 2 megapixels)");
}

}  // namespace

std::optional<std::pair<int, int>> image_header_size(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::array<unsigned char, 24> h{};
  if (!f.read(reinterpret_cast<char*>(h.data()), 2)) return std::nullopt;
  if (h[0] == 0xFF && h[1] == 0xD8) return jpeg_size(f);
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  if (!f.read(reinterpret_cast<char*>(h.data() + 2), 22)) return std::nullopt;
  if (std::equal(png, png + 8, h.begin()) && std::equal(h.begin() + 12, h.begin() + 16, "IHDR"))
    return std::make_pair(int(big_endian(h.data() + 16, 4) & 0x7FFFFFFF),
                          int(big_endian(h.data() + 20, 4) & 0x7FFFFFFF));
  return std::nullopt;
}

cv::Mat read_image(const std::string& path, int flags) {
  if (const auto size = image_header_size(path)) check(path, uint64_t(size->first), uint64_t(size->second));
  cv::Mat m = cv::imread(path, flags);
  if (!m.empty()) check(path, uint64_t(m.cols), uint64_t(m.rows));
  return m;
}

}  // namespace esam::io
