#pragma once
// The largest image the readers decode, checked from the file's header before any pixel is decoded, so a
// huge (or forged) image gives a clear error instead of gigabytes of allocations. Real RGB-D colour is
// 0.3–1.3 megapixels; the limit leaves room for photos at full sensor size.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include <opencv2/core.hpp>

namespace esam::io {

constexpr uint64_t kMaxImagePixels = 64'000'000;

// Width and height from a PNG or JPEG header (nullopt for another format or an unreadable header).
std::optional<std::pair<int, int>> image_header_size(const std::string& path);

// cv::imread with the limit: throws esam::Error naming `path` when its header (or, for other formats, the
// decoded image) exceeds kMaxImagePixels. An unreadable file comes back empty, as from cv::imread.
cv::Mat read_image(const std::string& path, int flags);

}  // namespace esam::io
