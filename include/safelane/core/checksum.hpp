#pragma once
// Checksums, one home: SHA-256 (FIPS 180-4) of bytes and of files, as 64 lower-case hex digits,
// the identity of a model file recorded with a result (docs/models.md), computed by OpenSSL's
// libcrypto; and FNV-1a 64, the fingerprint inside model files and of a sweep's configuration.
#include <cstdint>
#include <string>

namespace safelane {

/// SHA-256 of `bytes` as 64 lower-case hex digits.
std::string Sha256Hex(const std::string& bytes);
/// SHA-256 of the file's bytes; throws InputError(path) when it cannot be read.
std::string FileSha256Hex(const std::string& path);

/// FNV-1a 64 (Fowler, Noll and Vo; draft-eastlake-fnv) of `bytes` from `offset_basis`, as 16
/// lower-case hex digits. Not a security hash: it detects corruption and tells configurations
/// apart.
std::string Fnv1a64Hex(const std::string& bytes, std::uint64_t offset_basis);
/// The published FNV-1a 64 offset basis: the sweeps' configuration fingerprint (config_hash).
inline constexpr std::uint64_t kFnv1a64OffsetBasis = 14695981039346656037ull;
/// The offset basis of the model files' checksum_fnv1a64: one digit short of the published one
/// (0x14650fb0739d0383), kept because every model file written so far uses it (docs/models.md,
/// "The checksum").
inline constexpr std::uint64_t kModelFileFnvOffsetBasis = 1469598103934665603ull;

}  // namespace safelane
