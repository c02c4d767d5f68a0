// Scenario files: the built-ins, validation errors naming key and file, the randomised family.
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "traffic/scenario_json.hpp"
#include "safelane/core/error.hpp"
#include "safelane/traffic/scenario.hpp"

using namespace safelane;
using nlohmann::json;

namespace {
std::string SourceDir() {
  const char* d = std::getenv("SAFELANE_SOURCE_DIR");
  return d ? d : SAFELANE_TEST_SOURCE_DIR;
}

json Base() { return json::parse(BuiltinScenarioText("lane-change")); }

// The message of the InputError that parsing `j` throws ("" if none).
std::string ErrorOf(const json& j) {
  try {
    ParseScenario(j, "test.json");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("Both paper scenarios are built in and equal the shipped files", "[unit][sim]") {
  for (const std::string& name : BuiltinScenarioNames()) {
    INFO(name);
    const Scenario s = BuiltinScenario(name);
    CHECK(s.name == name);
    const std::string path = SourceDir() + "/scenarios/" + name + ".json";
    const Scenario f = LoadScenario(path);
    CHECK(ScenarioToJson(s) == ScenarioToJson(f));
    CHECK(ResolveScenario(name).name == name);
    CHECK(s.family.has_value());
  }
  CHECK_THROWS_AS(BuiltinScenario("no-such"), InvalidParameter);
}

TEST_CASE("The paper scenarios contain behaviour a constant-velocity prediction gets wrong", "[unit][sim]") {
  const Scenario lc = BuiltinScenario("lane-change");
  CHECK(lc.ego.lane == 2);
  CHECK(lc.ego.target_lane == 3);
  int in_target = 0;
  for (const AgentSpec& a : lc.agents) in_target += a.lane == 3;
  CHECK(in_target == 3);
  bool accelerates = false, brakes = false;
  for (const ScriptedEvent& e : lc.events) {
    const AgentSpec& a = *std::find_if(lc.agents.begin(), lc.agents.end(), [&](const AgentSpec& x) { return x.id == e.agent_id; });
    if (a.lane != 3) continue;
    accelerates |= e.kind == ScriptedEvent::Kind::kSpeedChange && e.desired_speed_mps > a.speed_mps + 2.0;
    brakes |= e.kind == ScriptedEvent::Kind::kBrake && e.decel_mps2 >= 2.0;
  }
  CHECK(accelerates);
  CHECK(brakes);

  const Scenario eb = BuiltinScenario("emergency-braking");
  REQUIRE(eb.events.size() == 1);
  const ScriptedEvent& e = eb.events[0];
  CHECK(e.kind == ScriptedEvent::Kind::kBrake);
  CHECK(e.time_s == Approx(15.0));
  const AgentSpec& truck = eb.agents[0];
  CHECK(truck.type == AgentType::kTruck);
  CHECK(truck.lane == eb.ego.lane);
  CHECK(truck.dx_m > 0.0);
  CHECK(e.agent_id == truck.id);
  CHECK(e.decel_mps2 == Approx(VehicleParameters::RigidTruck().max_decel_mps2));
}

TEST_CASE("An unknown key is an error naming the key and the file", "[unit][sim]") {
  json j = Base();
  j["agents"][1]["spead_mps"] = 3.0;
  const std::string msg = ErrorOf(j);
  CHECK_THAT(msg, Catch::Contains("test.json") && Catch::Contains("agents[1].spead_mps") && Catch::Contains("unknown key"));
  j = Base();
  j["family"]["gap_offset"] = {1, 2};
  CHECK_THAT(ErrorOf(j), Catch::Contains("family.gap_offset: unknown key"));
  j = Base();
  j["events"][1]["lane"] = 2;  // not a key of a brake event
  CHECK_THAT(ErrorOf(j), Catch::Contains("events[1].lane: unknown key"));
  j = Base();
  j["agents"][0]["driver"]["politness"] = 0.1;
  CHECK_THAT(ErrorOf(j), Catch::Contains("agents[0].driver.politness: unknown key"));
}

TEST_CASE("Out-of-range and wrongly typed values are errors naming the key", "[unit][sim]") {
  json j = Base();
  j["agents"][0]["speed_mps"] = -3.0;
  CHECK_THAT(ErrorOf(j), Catch::Contains("test.json") && Catch::Contains("agents[0].speed_mps: must be in"));
  j = Base();
  j["road"]["lane_count"] = 2.5;
  CHECK_THAT(ErrorOf(j), Catch::Contains("road.lane_count: must be an integer"));
  j = Base();
  j["ego"]["target_lane"] = 4;  // 3 lanes
  CHECK_THAT(ErrorOf(j), Catch::Contains("ego.target_lane"));
  j = Base();
  j["events"][0]["agent"] = 9;
  CHECK_THAT(ErrorOf(j), Catch::Contains("events[0].agent: no agent with id 9"));
  j = Base();
  j["agents"][1]["dx_m"] = 1.0;  // on top of the ego? no: lane 3. On top of agent 1? no. Put it in lane 2:
  j["agents"][1]["lane"] = 2;
  CHECK_THAT(ErrorOf(j), Catch::Contains("agents[1].dx_m: overlaps the ego"));
  j = Base();
  j["family"]["brake_decel_mps2"] = {4.0, 3.0};
  CHECK_THAT(ErrorOf(j), Catch::Contains("family.brake_decel_mps2: must satisfy"));
  j = Base();
  j["events"][1]["type"] = "teleport";
  CHECK_THAT(ErrorOf(j), Catch::Contains("events[1].type: must be one of"));
  j = json::parse(BuiltinScenarioText("emergency-braking"));
  j["events"][0]["decel_mps2"] = 6.0;  // the truck's limit is 5
  CHECK_THAT(ErrorOf(j), Catch::Contains("events[0].decel_mps2: exceeds") && Catch::Contains("rigid-truck-18t"));
  j = Base();
  j.erase("duration_s");
  CHECK_THAT(ErrorOf(j), Catch::Contains("duration_s: is required"));
}

TEST_CASE("A missing file and malformed JSON are errors naming the file", "[unit][sim]") {
  try {
    LoadScenario("/nonexistent/where.json");
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.file() == "/nonexistent/where.json");
    CHECK_THAT(std::string(e.what()), Catch::Contains("cannot open"));
  }
  const auto path = std::filesystem::temp_directory_path() / "safelane_sim_bad_scenario.json";
  {
    std::ofstream out(path);
    out << "{\n  \"name\": \"x\",\n  \"duration_s\": 5,,\n}\n";
  }
  try {
    LoadScenario(path.string());
    FAIL("no error");
  } catch (const InputError& e) {
    CHECK(e.file() == path.string());
    CHECK(e.line() == 3);
  }
  std::filesystem::remove(path);
}

TEST_CASE("The randomised family: same seed, same scenario, values within the ranges", "[unit][sim]") {
  const Scenario base = BuiltinScenario("emergency-braking");
  const Scenario a = SampleScenario(base, 11), b = SampleScenario(base, 11), c = SampleScenario(base, 12);
  CHECK(ScenarioToJson(a) == ScenarioToJson(b));
  CHECK(ScenarioToJson(a) != ScenarioToJson(c));
  const ScenarioFamily& f = *base.family;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const Scenario s = SampleScenario(base, seed);
    CHECK(s.seed == seed);
    CHECK(s.ego.speed_mps >= f.ego_speed_mps->min);
    CHECK(s.ego.speed_mps <= f.ego_speed_mps->max);
    for (std::size_t i = 0; i < s.agents.size(); ++i) {
      const double off = s.agents[i].dx_m - base.agents[i].dx_m;
      CHECK(off >= f.gap_offset_m->min);
      CHECK(off <= f.gap_offset_m->max);
      CHECK(s.agents[i].driver.mobil_enabled == base.agents[i].driver.mobil_enabled);
    }
    const ScriptedEvent& e = s.events[0];
    CHECK(e.decel_mps2 >= f.brake_decel_mps2->min);
    CHECK(e.decel_mps2 <= 5.0);
    CHECK(e.time_s >= 15.0 + f.event_time_offset_s->min - 1e-12);
    CHECK(e.time_s <= 15.0 + f.event_time_offset_s->max + 1e-12);
  }
  Scenario no_family = base;
  no_family.family.reset();
  CHECK_THROWS_AS(SampleScenario(no_family, 1), InputError);
}

TEST_CASE("A scenario becomes a traffic world with the ego placed", "[unit][sim]") {
  const Scenario s = BuiltinScenario("lane-change");
  const TrafficWorld w = MakeTrafficWorld(s);
  REQUIRE(w.ego().has_value());
  CHECK(w.ego()->state.y_m == Highway(s.road).LaneCenterY(2));
  CHECK(w.agents().size() == 3);
  CHECK(w.agents()[0].x_m == Approx(s.ego.x_m + 32.0));
  CHECK(w.agents()[0].y_m == Highway(s.road).LaneCenterY(3));
}
