#pragma once
// Output files are written whole or not at all: the bytes go to a temporary file beside the target,
// which is then renamed over it, so a later error (or a crash) never leaves a half-written file and the
// outputs written before stay valid.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace esam::output {

// Throws esam::Error naming `path` when the folder is missing or the file cannot be written.
void write_file_atomic(const std::string& path, std::string_view bytes);
void write_file_atomic(const std::string& path, const std::vector<uint8_t>& bytes);

// Creates `dir` (and parents) if needed; throws naming it when that fails or it is not a folder.
void ensure_directory(const std::string& dir);

}  // namespace esam::output
