// The shared NGSIM US-101 subset for tests: $SAFELANE_SHARED_DATA/ngsim-us101-subset (.ci/run
// sets the variable). Unset, as in a user's clone, a test that needs it is skipped with a
// message; set but without the data, it fails.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>

namespace safelane::test {

/// $SAFELANE_SHARED_DATA/ngsim-us101-subset, or "" when the variable is unset or empty.
inline std::string SharedSubsetDir() {
  const char* env = std::getenv("SAFELANE_SHARED_DATA");
  if (env == nullptr || *env == '\0') return "";
  return std::string(env) + "/ngsim-us101-subset";
}

}  // namespace safelane::test

/// Declares `const std::string var` = the subset's directory followed by `sub` ("" or "/tracks"),
/// returns from the test with a warning when SAFELANE_SHARED_DATA is unset, and requires the
/// directory to exist otherwise.
#define SAFELANE_REQUIRE_SHARED_SUBSET(var, sub)                                                      \
  if (safelane::test::SharedSubsetDir().empty()) {                                                    \
    WARN("SAFELANE_SHARED_DATA is not set: skipping this NGSIM subset test (set it to ../shared/data)"); \
    return;                                                                                           \
  }                                                                                                   \
  const std::string var = safelane::test::SharedSubsetDir() + (sub);                                  \
  REQUIRE(std::filesystem::is_directory(var))
