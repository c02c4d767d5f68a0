// SHA-256 (core/checksum.hpp) against the FIPS 180-4 examples (NIST's SHA256.pdf, SHA2
// additional examples): a one-block and a two-block message and one million 'a'.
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
