#pragma once
// The JSON of scenario files (safelane/traffic/scenario.hpp), private to src/ and the tests:
// nlohmann/json stays out of the public headers.
#include <nlohmann/json.hpp>
#include <string>

#include "safelane/traffic/scenario.hpp"

namespace safelane {

/// Parses and validates a scenario; `source` names it in errors.
Scenario ParseScenario(const nlohmann::json& j, const std::string& source);

/// The scenario as its file's JSON (every field, the family included).
nlohmann::json ScenarioToJson(const Scenario& s);

/// What SampleScenario drew for a family member, for the per-episode records of a Monte-Carlo
/// sweep: `{"member", "ego_speed_mps", "agents": {"<id>": {"dx_m", "speed_mps",
/// "desired_speed_mps", "time_headway_s", "min_gap_m", "max_accel_mps2",
/// "comfortable_decel_mps2"}}, "events": {"<index>": {"kind", "agent", "time_s"[, "decel_mps2"]}}}`.
nlohmann::json SampledParametersJson(const Scenario& s);

}  // namespace safelane
