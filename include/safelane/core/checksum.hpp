#pragma once
// SHA-256 (FIPS 180-4) of bytes and of files, as 64 lower-case hex digits: the identity of a
// model file recorded with a result (docs/models.md). Computed by OpenSSL's libcrypto.
#include <string>

namespace safelane {

/// SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(const std::string& bytes);
/// SHA-256 of the file's bytes; throws InputError(path) when it cannot be read.
std::string FileSha256Hex(const std::string& path);

}  // namespace safelane
