// detail::StrictJsonObject (src/core/strict_json.hpp), under the configuration and scenario
// readers: the keys asked for are known, present or not; the first other key is reported.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "core/strict_json.hpp"

using safelane::detail::StrictJsonObject;

TEST_CASE("A strict JSON object reports the first key never asked for", "[unit][sim]") {
  const nlohmann::json j = {{"speed_mps", 25.0}, {"lane", 2}, {"spead_mps", 3.0}};
  StrictJsonObject o(j);
  REQUIRE(o.Find("speed_mps") != nullptr);
  CHECK(o.Find("speed_mps")->get<double>() == 25.0);
  CHECK(o.Find("length_m") == nullptr);  // absent, but known from now on
  CHECK(o.FirstUnknownKey() == "lane");  // the object's order: lane before spead_mps
  o.Find("lane");
  CHECK(o.FirstUnknownKey() == "spead_mps");
  o.Find("spead_mps");
  CHECK_FALSE(o.FirstUnknownKey().has_value());
  // Not an object: no keys, so nothing unknown (the readers reject the type themselves).
  const nlohmann::json number = 3;
  CHECK_FALSE(StrictJsonObject(number).FirstUnknownKey().has_value());
}
