#pragma once
// Headerless little-endian binary arrays (the shared .bin formats: float32 V×6 points, int64 V masks,
// uint32 index lists) and small JSON files, read whole with errors that name the file.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace esam::eval {

// Reads `path` as rows of `row_elems` values of T. Throws esam::Error naming the file when it is
// missing or unreadable, or when its length is not a whole number of rows (row = row_elems·sizeof(T)).
template <class T>
std::vector<T> read_binary_rows(const std::string& path, size_t row_elems);

// Parses a JSON file; throws esam::Error naming the file when it is missing or not valid JSON.
nlohmann::json read_json_file(const std::string& path);

// The integer at j, which must be a JSON integer in [lo, hi]; `what` names it (file and key) in the error.
int64_t json_integer(const nlohmann::json& j, int64_t lo, int64_t hi, const std::string& what);

}  // namespace esam::eval
