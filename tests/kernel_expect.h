#pragma once
// Test helpers of the kernel suites: exact comparison for outputs that must be bit-identical to the
// reference (copies, indices, max), reporting the count and the first mismatch instead of whole vectors;
// and checks that an op call throws esam::Error whose message contains a given text.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include "esam/error.h"

namespace esam::test {

template <class T>
void expect_equal(const std::vector<T>& got, const std::vector<T>& want, const std::string& what = "") {
  ASSERT_EQ(got.size(), want.size()) << what;
  size_t bad = 0, first = 0;
  for (size_t i = 0; i < got.size(); ++i)
    if (std::memcmp(&got[i], &want[i], sizeof(T)) != 0 && !bad++) first = i;
  EXPECT_EQ(bad, 0u) << what << ": " << bad << " mismatches, first at " << first << ": got " << got[first] << " want "
                     << want[first];
}

template <class F>
void expect_error(F&& f, const std::string& text) {
  try {
    f();
    ADD_FAILURE() << "no error, expected one containing: " << text;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

// The message of the esam::Error that f throws, or "" when it throws none (for several checks on one
// message).
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace esam::test
