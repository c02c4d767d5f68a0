// The configuration layer (safelane/experiment/config.hpp): defaults -> file -> load gives identical
// structs; unknown keys, wrong types and out-of-range values are errors naming the file and the
// dotted key; absent keys keep their values; a result file's recorded configuration loads.
#include <catch2/catch.hpp>
#include <limits>

#include "safelane/core/error.hpp"
#include "experiment/config_json.hpp"

using namespace safelane;
using nlohmann::json;

namespace {

// Loads `section` of `text` onto a copy of `start` and returns its JSON.
template <typename T>
json LoadOnto(const std::string& text, const std::string& section, T start) {
  const ConfigFile f = ParseConfigText(text, "test.json");
  REQUIRE(LoadConfigSection(f, section, start));
  return ConfigToJson(start);
}

// The message of the InputError that loading `text` throws ("" when none).
std::string LoadError(const std::string& text) {
  try {
    const ConfigFile f = ParseConfigText(text, "test.json");
    ComparisonOptions c;
    LoadConfigSection(f, "closed_loop", c);
  } catch (const InputError& e) {
    CHECK(e.file() == "test.json");
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("config: every section's defaults survive defaults -> text -> load", "[unit][sim][config]") {
  const json all = DefaultConfig("all");
  const std::string text = all.dump(2);
  // Each section loaded onto deliberately different start values must give the defaults back:
  // loading from defaults onto defaults would pass even if nothing were read.
  ComparisonOptions cl;
  cl.models = "ngsim";
  cl.controller.mpc.weights.heading = 123.0;
  cl.controller.mpc.max_steering_rate_radps = 0.1;
  cl.controller.planner.algorithm = LaneChangeAlgorithm::kDerivativeFreeCobyla;
  cl.episode.plant.model.tyre_model = TyreModel::kLinear;
  cl.episode.observer.noise_seed = 99;
  cl.controller.mpc.ipopt.string_options = {{"derivative_test", "first-order"}};
  CHECK(LoadOnto(text, "closed_loop", cl) == all["closed_loop"]);
  CHECK(LoadOnto(text, "closed_loop", cl) == ConfigToJson(ComparisonOptions{}));

  TrainOptions tr;
  tr.kind = ModelKind::kNio;
  tr.adam.beta2 = 0.5;
  tr.seed = 77;
  CHECK(LoadOnto(text, "train", tr) == ConfigToJson(TrainOptions{}));
  ProtocolOptions pr;
  pr.highway.lane_count = 7;
  pr.split_seed = 5;
  CHECK(LoadOnto(text, "protocol", pr) == ConfigToJson(ProtocolOptions{}));
  CHECK(LoadOnto(text, "vehicle", VehicleParameters::RigidTruck()) == ConfigToJson(VehicleParameters::Bmw320i()));
  CHECK(LoadOnto(text, "truck", VehicleParameters::Bmw320i()) == ConfigToJson(VehicleParameters::RigidTruck()));
  GippsParameters g;
  g.reaction_time_s = 2.5;
  CHECK(LoadOnto(text, "gipps", g) == ConfigToJson(GippsParameters{}));
  RssParameters r;
  r.response_time_s = 0.3;
  CHECK(LoadOnto(text, "rss", r) == ConfigToJson(RssParameters{}));
  RaiParameters rai;
  rai.field_kappa_s = 4.0;
  CHECK(LoadOnto(text, "rai", rai) == ConfigToJson(RaiParameters{}));
  LaneChangePlannerParameters pl;
  pl.grid_delays = 3;
  CHECK(LoadOnto(text, "planner", pl) == ConfigToJson(LaneChangePlannerParameters{}));
  MpcSettings m = MpcSettings::ReferenceProblem();
  CHECK(LoadOnto(text, "mpc", m) == ConfigToJson(MpcSettings{}));
  IpoptSettings ip;
  ip.mu_strategy = "adaptive";
  CHECK(LoadOnto(text, "ipopt", ip) == ConfigToJson(IpoptSettings{}));
}

TEST_CASE("config: non-default values, infinities and Ipopt option lists round-trip", "[unit][sim][config]") {
  ComparisonOptions c;
  c.controller.mpc.weights.speed = 0.1 + 0.2;  // not a short decimal: needs all 17 digits
  c.controller.mpc.max_steering_rate_radps = kMpcInfinity;
  c.controller.mpc.min_y_m = -kMpcInfinity;
  c.controller.mpc.safety.kind = MpcSafetyOptions::Kind::kEllipse;
  c.controller.mpc.ipopt.numeric_options = {{"bound_push", 1e-3}};
  c.controller.mpc.ipopt.integer_options = {{"mumps_pivot_order", 0}};
  c.episode.plant.cvode.method = CvodeOptions::Method::kAdams;
  c.episode.plant.cvode.max_steps = 123456789012L;
  const std::string text = json{{"closed_loop", ConfigToJson(c)}}.dump();
  ComparisonOptions back;
  const ConfigFile f = ParseConfigText(text, "t.json");
  REQUIRE(LoadConfigSection(f, "closed_loop", back));
  CHECK(back.controller.mpc.weights.speed == c.controller.mpc.weights.speed);  // bit for bit
  CHECK(back.controller.mpc.max_steering_rate_radps == kMpcInfinity);
  CHECK(back.controller.mpc.min_y_m == -kMpcInfinity);
  CHECK(back.controller.mpc.safety.kind == MpcSafetyOptions::Kind::kEllipse);
  CHECK(back.controller.mpc.ipopt.numeric_options == c.controller.mpc.ipopt.numeric_options);
  CHECK(back.controller.mpc.ipopt.integer_options == c.controller.mpc.ipopt.integer_options);
  CHECK(back.episode.plant.cvode.method == CvodeOptions::Method::kAdams);
  CHECK(back.episode.plant.cvode.max_steps == 123456789012L);
  CHECK(ConfigToJson(back) == ConfigToJson(c));
}

TEST_CASE("config: absent keys keep their values", "[unit][sim][config]") {
  ComparisonOptions c;
  c.controller.mpc.weights.heading = 42.0;
  const ConfigFile f = ParseConfigText(R"({"closed_loop": {"controller": {"mpc": {"weights": {"speed": 2.0}}}}})", "t.json");
  REQUIRE(LoadConfigSection(f, "closed_loop", c));
  CHECK(c.controller.mpc.weights.speed == 2.0);
  CHECK(c.controller.mpc.weights.heading == 42.0);
  GippsParameters g;
  CHECK_FALSE(LoadConfigSection(f, "gipps", g));  // section absent: nothing changes
}

TEST_CASE("config: errors name the file and the dotted key", "[unit][sim][config]") {
  using Catch::Matchers::Contains;
  CHECK_THAT(LoadError(R"({"closed_loop": {"controller": {"mpc": {"wieghts": {}}}}})"),
             Contains("test.json") && Contains("closed_loop.controller.mpc.wieghts: unknown key"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"controller": {"mpc": {"weights": {"heading": -1}}}}})"),
             Contains("closed_loop.controller.mpc.weights.heading"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"controller": {"mpc": {"horizon_steps": 2.5}}}})"),
             Contains("closed_loop.controller.mpc.horizon_steps: must be an integer"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"episode": {"plant": {"model": {"tyre_model": "magic"}}}}})"),
             Contains("closed_loop.episode.plant.model.tyre_model: expected one of linear, fiala, pacejka"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"episode": {"observer": {"sample_period_s": -0.2}}}})"),
             Contains("closed_loop.episode.observer.sample_period_s"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"models": "nope"}})"), Contains("closed_loop.models"));
  CHECK_THAT(LoadError(R"({"closed_loop": {"controller": {"mpc": {"ipopt": {"string_options": {"linear_solver": 3}}}}}})"),
             Contains("closed_loop.controller.mpc.ipopt.string_options.linear_solver: must be a string"));
  // Sections the command does not read are checked too, and unknown sections are errors.
  CHECK_THAT(LoadError(R"({"gipps": {"reaction_time_s": "fast"}})"), Contains("gipps.reaction_time_s: must be a number"));
  CHECK_THAT(LoadError(R"({"closed_lop": {}})"), Contains("closed_lop: unknown section"));
  CHECK_THAT(LoadError("{\n  \"closed_loop\": {,}\n}"), Contains("test.json:2: invalid JSON"));
  CHECK_THAT(LoadError(R"([1, 2])"), Contains("must be a JSON object"));
  // A value that is fine leaves no error: the helper reports "" then.
  CHECK(LoadError(R"({"closed_loop": {"controller": {"mpc": {"weights": {"heading": 1}}}}})").empty());
}

TEST_CASE("config: a result file's recorded configuration is its configuration", "[unit][sim][config]") {
  const std::string result = R"({"scenarios": {}, "provenance": {"commit": "x"},
    "config": {"closed_loop": {"lane_centre_tolerance_m": 0.25}}})";
  const ConfigFile f = ParseConfigText(result, "summary.json");
  ComparisonOptions c;
  REQUIRE(LoadConfigSection(f, "closed_loop", c));
  CHECK(c.lane_centre_tolerance_m == 0.25);
  // Without the provenance member it is not a result file: "config" is an unknown section.
  CHECK_THROWS_AS(ParseConfigText(R"({"config": {}})", "x.json"), InputError);
}

TEST_CASE("config: default files of every section, and unknown section names rejected", "[unit][sim][config]") {
  for (const std::string& s : ConfigSectionNames()) {
    const json d = DefaultConfig(s);
    if (s == "scenario") {
      CHECK(d.contains("agents"));
      continue;
    }
    REQUIRE(d.contains(s));
    CHECK_NOTHROW(ParseConfigText(d.dump(), s + ".json"));
  }
  CHECK_THROWS_AS(DefaultConfig("mcp"), InvalidParameter);
}
