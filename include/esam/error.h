#pragma once
/// @file
/// The single error type of ESAM-VK: every failure a user can reach (Vulkan errors, bad input, missing
/// files, corrupt weights, missing features) is thrown as esam::Error with the failing call or file and
/// its context in the message ("<file, option or call>: <what>").
#include <stdexcept>
#include <string>

#include "esam/export.h"

namespace esam {

/// What ESAM-VK throws; what() is the message.
class ESAM_API Error : public std::runtime_error {
 public:
  explicit Error(const std::string& what) : std::runtime_error(what) {}
  ~Error() override;
};

/// Throws esam::Error("<where>: <what>") — used for argument and shape checks.
[[noreturn]] ESAM_API void fail(const std::string& where, const std::string& what);

inline void require(bool ok, const char* where, const std::string& what) {
  if (!ok) fail(where, what);
}

}  // namespace esam
