// libFuzzer harness: scenario JSON (ParseScenarioText) on arbitrary text. Bad input must end
// in InputError (or InvalidParameter); a scenario that parses must survive the round trip
// ScenarioToJson -> ParseScenario unchanged, sampling of its family, and building its world.
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "traffic/scenario_json.hpp"
#include "safelane/core/error.hpp"
#include "safelane/traffic/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safelane;
  const std::string text(reinterpret_cast<const char*>(data), size);
  Scenario s;
  try {
    s = ParseScenarioText(text, "fuzz.json");
  } catch (const InputError&) {
    return 0;
  } catch (const InvalidParameter&) {
    return 0;
  }
  // A valid scenario: what it writes, it must read back, to the same JSON.
  const nlohmann::json j = ScenarioToJson(s);
  const Scenario back = ParseScenario(j, "roundtrip");
  if (ScenarioToJson(back) != j) std::abort();
  (void)MakeTrafficWorld(s);
  if (s.family) {
    try {
      (void)SampleScenario(s, 1);
    } catch (const InputError&) {  // a family whose draws always overlap is reported, not a crash
    }
  }
  return 0;
}
