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

// Several files that belong together (a run directory): each is staged under a temporary name beside
// its target, and commit() renames them all in staging order, so a failure while producing any of them
// leaves every old file untouched. The last file staged marks the set complete: commit() removes its old
// version before replacing any other file, so a process killed during commit() leaves the folder without
// the marker (an unfinished result), never the old marker beside new files. Uncommitted temporaries are
// removed on destruction; those of a killed process by remove_stale_temporaries.
class FileBatch {
 public:
  FileBatch() = default;
  FileBatch(const FileBatch&) = delete;
  FileBatch& operator=(const FileBatch&) = delete;
  ~FileBatch();
  void stage(const std::string& path, std::string_view bytes);  // throws naming `path`
  void commit();                                                // throws naming the file it could not replace

 private:
  std::vector<std::pair<std::string, std::string>> staged_;  // (temporary, target)
};

// Removes the temporaries that a killed process (no longer running) left beside `targets`. Returns how many.
size_t remove_stale_temporaries(const std::vector<std::string>& targets);

// Creates `dir` (and parents) if needed; throws naming it when that fails or it is not a folder.
void ensure_directory(const std::string& dir);

}  // namespace esam::output
