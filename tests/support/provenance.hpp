#pragma once
// Checks that a result file's provenance block is the toolkit's one block
// (safelane/core/provenance.hpp): the same keys as this build's, and this build's commit.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/provenance_json.hpp"

namespace safelane::test {

inline void CheckProvenanceBlock(const nlohmann::json& block) {
  const nlohmann::json expected = ToJson(CurrentProvenance(""));
  REQUIRE(block.is_object());
  CHECK(block.size() == expected.size());
  for (const auto& [key, value] : expected.items()) {
    INFO("provenance." << key);
    CHECK(block.contains(key));
  }
  CHECK(block.value("commit", "") == expected.at("commit"));
}

}  // namespace safelane::test
