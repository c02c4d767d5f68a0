// libFuzzer harness: configuration files (ParseConfigText, docs/configuration.md) on arbitrary
// text, then every section the text has loaded onto the defaults. Bad input must end in
// InputError (or InvalidParameter); a file that loads must write back, through ConfigToJson, a
// configuration that loads to the same JSON.
#include <cstdint>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>

#include "safelane/core/error.hpp"
#include "experiment/config_json.hpp"

namespace {
template <typename T>
void RoundTrip(const safelane::ConfigFile& f, const std::string& section, T value) {
  if (!safelane::LoadConfigSection(f, section, value)) return;
  const nlohmann::json j = safelane::ConfigToJson(value);
  const safelane::ConfigFile back = safelane::ConfigFileOf("roundtrip", {{section, j}});
  T again = value;
  safelane::LoadConfigSection(back, section, again);  // throws (and so crashes the harness) if its own output is refused
  if (safelane::ConfigToJson(again) != j) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace safelane;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const ConfigFile f = ParseConfigText(text, "fuzz.json");
    RoundTrip(f, "closed_loop", ComparisonOptions{});
    RoundTrip(f, "ipopt", IpoptSettings{});
    RoundTrip(f, "mpc", MpcSettings{});
    RoundTrip(f, "vehicle", VehicleParameters::Bmw320i());
    RoundTrip(f, "gipps", GippsParameters{});
    RoundTrip(f, "rai", RaiParameters{});
    RoundTrip(f, "planner", LaneChangePlannerParameters{});
    RoundTrip(f, "train", TrainOptions{});
    RoundTrip(f, "protocol", ProtocolOptions{});
  } catch (const InputError&) {
  } catch (const InvalidParameter&) {
  }
  return 0;
}
