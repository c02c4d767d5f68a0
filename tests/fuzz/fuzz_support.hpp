#pragma once
// Shared by the libFuzzer harnesses: the readers take a path, so each input is written to one
// temporary file per process (in $TMPDIR or /tmp), which the harness reuses for every input.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace safelane::fuzz {

inline const std::string& TempPath(const char* tag) {
  static const std::string path = [tag] {
    const char* dir = std::getenv("TMPDIR");
    return std::string(dir && *dir ? dir : "/tmp") + "/safelane-fuzz-" + tag + "-" + std::to_string(::getpid());
  }();
  return path;
}

/// Writes the bytes to the harness's temporary file and returns its path.
inline const std::string& WriteTemp(const char* tag, const std::uint8_t* data, std::size_t size) {
  const std::string& path = TempPath(tag);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  return path;
}

}  // namespace safelane::fuzz
