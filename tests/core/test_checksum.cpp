// SHA-256 (core/checksum.hpp) against the FIPS 180-4 examples (NIST's SHA256.pdf, SHA2
// additional examples): a one-block and a two-block message and one million 'a'; FNV-1a 64
// against the published vectors (draft-eastlake-fnv's test suite) and the model files' basis.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"

using namespace safelane;

TEST_CASE("SHA-256 gives the FIPS 180-4 digests", "[unit][checksum]") {
  CHECK(Sha256Hex("abc") == "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  CHECK(Sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq") ==
        "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  CHECK(Sha256Hex(std::string(1000000, 'a')) == "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
  CHECK(Sha256Hex("") == "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST_CASE("the SHA-256 of a file is that of its bytes", "[unit][checksum]") {
  const auto path = std::filesystem::temp_directory_path() / ("safelane-sha256-" + std::to_string(::getpid()) + ".bin");
  { std::ofstream(path, std::ios::binary) << std::string("ab\0c\n", 5); }
  CHECK(FileSha256Hex(path.string()) == Sha256Hex(std::string("ab\0c\n", 5)));
  std::filesystem::remove(path);
  CHECK_THROWS_AS(FileSha256Hex(path.string()), InputError);
}

TEST_CASE("FNV-1a 64 gives the published hashes and the model files' checksums", "[unit][checksum]") {
  // The published basis: the hash of nothing is the basis itself, then "a" and "foobar".
  CHECK(Fnv1a64Hex("", kFnv1a64OffsetBasis) == "cbf29ce484222325");
  CHECK(Fnv1a64Hex("a", kFnv1a64OffsetBasis) == "af63dc4c8601ec8c");
  CHECK(Fnv1a64Hex("foobar", kFnv1a64OffsetBasis) == "85944171f73967e8");
  // The model files' basis (docs/models.md): "{}" as docs/prediction.md's worked example and
  // tests/python/test_model_file.py compute it.
  CHECK(Fnv1a64Hex("", kModelFileFnvOffsetBasis) == "14650fb0739d0383");
  CHECK(Fnv1a64Hex("{}", kModelFileFnvOffsetBasis) == "9bf65e00c699fdaf");
  // Bytes above 127 enter as unsigned octets (a sign-extended char would flip the high bits of
  // the xor), and a NUL is a byte like any other (values by the definition, in Python).
  CHECK(Fnv1a64Hex("\xff", kFnv1a64OffsetBasis) == "af64724c8602eb6e");
  CHECK(Fnv1a64Hex(std::string("a\0b", 3), kFnv1a64OffsetBasis) == "e5d29919042666b2");
}
