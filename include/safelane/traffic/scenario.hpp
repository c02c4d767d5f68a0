#pragma once
// Scenarios as JSON files (format in docs/simulation.md): the road, the ego's start and its
// target lane, the agents (type, lane, position relative to the ego, speed, driver), scripted
// events, the duration, and a randomised family (ranges of gaps, speeds, braking level and
// timing, driver parameters) with a seeded sampler for Monte-Carlo runs. Every key is checked:
// an unknown key or a value out of range is an InputError naming the file and the key.
// The paper's two scenarios are built in (BuiltinScenario) and also shipped as
// scenarios/lane-change.json and scenarios/emergency-braking.json.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>


#include "safelane/core/highway.hpp"
#include "safelane/core/state.hpp"
#include "safelane/traffic/driver.hpp"
#include "safelane/traffic/traffic_world.hpp"

namespace safelane {

struct EgoSpec {
  int lane = 2;
  double x_m = 0.0;
  double speed_mps = 25.0;
  double desired_speed_mps = 25.0;  ///< the speed the ego's controller tracks
  int target_lane = 2;              ///< the lane the ego must drive in from target_lane_time_s on
  double target_lane_time_s = 0.0;
  std::string vehicle = "bmw-320i"; ///< "bmw-320i" (VehicleParameters::Bmw320i)
};

struct AgentSpec {
  int id = 1;
  AgentType type = AgentType::kCar;
  int lane = 1;
  double dx_m = 0.0;       ///< centre position relative to the ego's centre
  double speed_mps = 25.0;
  DriverParameters driver; ///< fully resolved (type nominal values, desired speed = speed, unless given)
};

/// Ranges of the randomised family; an absent range leaves that quantity as in the base scenario.
struct ScenarioFamily {
  std::optional<UniformRange> gap_offset_m;          ///< added to every agent's dx_m (one draw per agent)
  std::optional<UniformRange> speed_offset_mps;      ///< added to every agent's speed (one draw per agent)
  std::optional<UniformRange> ego_speed_mps;         ///< the ego's initial speed (desired speed follows)
  std::optional<UniformRange> brake_decel_mps2;      ///< every brake event's level (capped by the vehicle)
  std::optional<UniformRange> event_time_offset_s;   ///< added to every event's time (one draw per event)
  std::optional<UniformRange> desired_speed_factor;  ///< agent desired speed = speed * factor (with sample_drivers)
  bool sample_drivers = false;                       ///< draw drivers from DriverDistribution::For(type)
};

struct Scenario {
  std::string name;
  std::string description;
  std::string source;            ///< file it came from, or "builtin:<name>"
  double duration_s = 20.0;
  double time_step_s = 0.1;      ///< traffic and control step
  std::uint64_t seed = 1;        ///< the seed it was sampled with (0 = the base scenario)
  /// The family member it is (SampleScenario's seed); empty for the base scenario, so that the
  /// base and member 0 (also seed 0) are told apart in every result.
  std::optional<std::uint64_t> member;
  HighwayParameters road;
  EgoSpec ego;
  std::vector<AgentSpec> agents;
  std::vector<ScriptedEvent> events;
  std::optional<ScenarioFamily> family;

  /// Consistency checks (lanes exist, no overlaps at t = 0, events name agents, braking within
  /// the vehicle's limit); throws InputError(source, key) naming the key.
  void Validate() const;
  VehicleState EgoInitialState() const;
  int TargetLaneAt(double t_s) const { return t_s >= ego.target_lane_time_s ? ego.target_lane : ego.lane; }
  VehicleParameters EgoVehicle() const;
};

/// Parses and validates a scenario file's text; `source` names it in errors (the JSON readers
/// and writers themselves: src/traffic/scenario_json.hpp).
Scenario ParseScenarioText(const std::string& text, const std::string& source);
/// Reads a file; a missing file or bad JSON is an InputError naming the file (and the line).
Scenario LoadScenario(const std::string& path);
/// "lane-change" or "emergency-braking"; throws InvalidParameter for another name.
Scenario BuiltinScenario(const std::string& name);
std::vector<std::string> BuiltinScenarioNames();
/// The embedded JSON text of a built-in scenario (what scenarios/<name>.json holds).
const std::string& BuiltinScenarioText(const std::string& name);
/// A scenario name, or a path to a .json file.
Scenario ResolveScenario(const std::string& name_or_path);

/// A member of the scenario's randomised family; the same seed gives the same scenario.
/// Draws that would make vehicles overlap are redrawn (derived seeds, at most 100 attempts).
Scenario SampleScenario(const Scenario& base, std::uint64_t seed);

/// The scenario as its file's JSON text (indented), so that ParseScenarioText gives it back.
std::string ScenarioToJsonText(const Scenario& s);


/// The traffic of a scenario at t = 0 (the ego is placed too).
TrafficWorld MakeTrafficWorld(const Scenario& s);

}  // namespace safelane
