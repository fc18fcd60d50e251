#pragma once
// The single error type of ESAM-VK: every failure a user can reach (Vulkan errors, bad input, missing
// features) is thrown as esam::Error with the failing call and its context in the message.
#include <stdexcept>
#include <string>

namespace esam {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
};

// Throws esam::Error("<where>: <what>") — used for argument and shape checks.
[[noreturn]] void fail(const std::string& where, const std::string& what);

inline void require(bool ok, const char* where, const std::string& what) {
  if (!ok) fail(where, what);
}

}  // namespace esam
