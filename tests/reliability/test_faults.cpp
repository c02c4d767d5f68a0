// Faults forced during closed-loop runs (docs/reliability.md): Ipopt at its iteration and time
// limits, Ipopt on non-finite problem data, a CVODE failure, predictors returning non-finite,
// absurd or missing trajectories, and the ego leaving the road. Each run must continue where it
// safely can (the MPC's fallback, recorded per step) or stop with a message, and the episode's
// record (metrics, summary.json) must say what happened.
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "sim/episode_json.hpp"
#include "experiment/metrics_json.hpp"
#include "reliability/cli_runner.hpp"
#include "safelane/control/mpc.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/experiment/comparison.hpp"
#include "safelane/sim/episode.hpp"
#include "safelane/sim/mpc_controller.hpp"
#include "safelane/traffic/scenario.hpp"

namespace {

using namespace safelane;

// 3 s, a leader 40 m ahead in the ego's lane and a car in the next lane: 30 MPC solves.
const char* const kTinyScenario = R"({
  "name": "tiny-faults",
  "duration_s": 3.0,
  "road": {"lane_count": 3, "lane_width_m": 3.75},
  "ego": {"lane": 2, "speed_mps": 25.0},
  "agents": [{"id": 1, "type": "car", "lane": 2, "dx_m": 40.0, "speed_mps": 24.0},
             {"id": 2, "type": "car", "lane": 3, "dx_m": -15.0, "speed_mps": 25.0}]
})";

Scenario Tiny() { return ParseScenarioText(kTinyScenario, "tiny-faults"); }

bool Finite(const VehicleState& s) { return std::isfinite(s.x_m + s.y_m + s.heading_rad + s.vx_mps + s.vy_mps + s.yaw_rate_radps); }

/// A test double of the Predictor interface whose forecasts are broken in a chosen way.
class BrokenPredictor final : public Predictor {
 public:
  enum class Kind { kNaN, kTeleport, kWrongTimes, kNoTracks, kReverse };
  explicit BrokenPredictor(Kind k) : kind_(k) {}
  std::string name() const override { return "broken"; }
  VehicleTrack Predict(const PredictionScene& scene, std::size_t i, const std::vector<double>& times) const override {
    VehicleTrack t = cv_.Predict(scene, i, times);
    std::vector<TrajectoryPoint> pts = t.trajectory.points();
    for (std::size_t k = 0; k < pts.size(); ++k) {
      if (kind_ == Kind::kNaN && k == pts.size() / 2) pts[k].y_m = std::numeric_limits<double>::quiet_NaN();
      if (kind_ == Kind::kTeleport && k == 3) pts[k].x_m -= 500.0;  // a vehicle 500 m behind where it was 0.4 s ago
      if (kind_ == Kind::kWrongTimes) pts[k].t_s += 1.0;
      // 5 m back at 2 s: 2.6 m behind the point before (2.4 m ahead at 24-25 m/s), well within
      // the speed rule; only max_plausible_reversal_m (1 m) rejects it.
      if (kind_ == Kind::kReverse && k == 19) pts[k].x_m -= 5.0;
    }
    VehicleTrack out;
    out.id = t.id;
    out.geometry = t.geometry;
    for (const auto& p : pts) out.trajectory.Append(p);
    return out;
  }
  std::vector<VehicleTrack> PredictAll(const PredictionScene& scene, const std::vector<double>& times) const override {
    if (kind_ == Kind::kNoTracks) return {};
    return Predictor::PredictAll(scene, times);
  }

 private:
  Kind kind_;
  ConstantVelocityPredictor cv_;
};

struct LoopOutcome {
  EpisodeResult episode;
  std::vector<MpcStepLog> log;
};

LoopOutcome RunWith(std::shared_ptr<const Predictor> p, const MpcControllerOptions& o = {}) {
  MpcController c(std::move(p), o);
  LoopOutcome r;
  r.episode = RunEpisode(Tiny(), c);
  r.log = c.log();
  return r;
}

}  // namespace

TEST_CASE("faults: a predictor's non-finite, absurd or missing forecasts are replaced and counted", "[integration][reliability]") {
  const LoopOutcome reference = RunWith(std::make_shared<ConstantVelocityPredictor>());
  REQUIRE(reference.episode.termination == "completed");
  for (const auto kind : {BrokenPredictor::Kind::kNaN, BrokenPredictor::Kind::kTeleport, BrokenPredictor::Kind::kWrongTimes,
                          BrokenPredictor::Kind::kNoTracks, BrokenPredictor::Kind::kReverse}) {
    DYNAMIC_SECTION("kind " << static_cast<int>(kind)) {
      const LoopOutcome r = RunWith(std::make_shared<BrokenPredictor>(kind));
      CHECK(r.episode.completed);
      CHECK(r.episode.termination == "completed");
      CHECK_FALSE(r.episode.ego_collided);
      REQUIRE(r.log.size() == reference.log.size());
      for (std::size_t k = 0; k < r.log.size(); ++k) {
        INFO("step " << k << ": " << r.log[k].prediction_fault);
        CHECK(r.log[k].prediction_faults == 2);  // both vehicles are within range at every step
        CHECK_FALSE(r.log[k].prediction_fault.empty());
        // The replacement is the constant-velocity forecast: the MPC solves as with the cv predictor.
        CHECK(IsSolved(r.log[k].stats.status));
        CHECK(r.log[k].stats.fallback == MpcFallback::kNone);
        CHECK(Finite(r.log[k].ego));
      }
      // Replaced by exactly what the cv predictor says, the run is the cv run, bit for bit.
      CHECK(r.log.back().ego.x_m == reference.log.back().ego.x_m);
    }
  }
  SECTION("a reversal within max_plausible_reversal_m is kept") {
    MpcControllerOptions o;
    o.max_plausible_reversal_m = 3.0;  // the forecast goes 2.6 m back
    const LoopOutcome r = RunWith(std::make_shared<BrokenPredictor>(BrokenPredictor::Kind::kReverse), o);
    REQUIRE(r.log.size() == reference.log.size());
    for (const MpcStepLog& l : r.log) CHECK(l.prediction_faults == 0);
  }
}

TEST_CASE("faults: Ipopt at its iteration limit (max_iter 1) falls back and the record counts it", "[integration][reliability]") {
  ComparisonOptions o;
  o.controller.mpc.ipopt.max_iter = 1;
  o.controller.mpc.ipopt.warm_start_max_iter = 1;
  const VariantRun run = RunVariant(Tiny(), "cv", o);
  CHECK(run.episode.termination == "completed");
  CHECK(run.metrics.mpc_faults.count("iteration_limit") == 1);
  CHECK(run.metrics.mpc_faults.at("iteration_limit") > 0);
  CHECK(run.metrics.fallbacks > 0);
  int kinds = 0;
  for (const auto& [k, n] : run.metrics.fallback_kinds) kinds += n;
  CHECK(kinds == run.metrics.fallbacks);
  for (const StepRecord& s : run.steps) CHECK(Finite(s.ego));
  const nlohmann::json j = MetricsJson(run.metrics);
  CHECK(j["termination"] == "completed");
  CHECK(j["mpc_faults"]["iteration_limit"].get<int>() == run.metrics.mpc_faults.at("iteration_limit"));
}

TEST_CASE("faults: Ipopt at its time limit falls back and the record counts it", "[integration][reliability]") {
  ComparisonOptions o;
  o.controller.mpc.ipopt.max_wall_time_s = 1e-9;  // expires before the first iteration ends
  const VariantRun run = RunVariant(Tiny(), "cv", o);
  CHECK(run.episode.termination == "completed");
  REQUIRE(run.metrics.mpc_faults.count("time_limit") == 1);
  CHECK(run.metrics.mpc_faults.at("time_limit") == static_cast<int>(run.steps.size()));
  CHECK(run.metrics.fallbacks == static_cast<int>(run.steps.size()));
  for (const StepRecord& s : run.steps) {
    CHECK(s.mpc_status == "time_limit");
    CHECK(s.fallback != "none");
  }
}

namespace {
/// A test double of the MpcReference interface whose target speed is NaN: the cost is not finite.
class NanReference final : public MpcReference {
 public:
  MpcTarget Sample(double) const override {
    MpcTarget t;
    t.speed_mps = std::numeric_limits<double>::quiet_NaN();
    return t;
  }
};
}  // namespace

TEST_CASE("faults: a non-finite cost makes Ipopt fail, the MPC falls back with a finite input", "[integration][reliability]") {
  const VehicleParameters v = VehicleParameters::Bmw320i();
  MpcSettings s = MpcSettings::DynamicDefault(-5.625, 5.625);
  // The fault under test, not the machine's speed: without the 80 ms limit (under the
  // sanitizers, on a loaded machine, the good solve below can run out of it).
  s.ipopt.max_wall_time_s = 1e6;
  NonlinearMpc mpc(DynamicBicycle(v, MpcDynamicBicycleOptions()), s);
  VehicleState x0;
  x0.vx_mps = 25.0;
  const MpcSolution first = mpc.Solve(0.0, mpc.StateVector(x0), {}, NanReference(), {});
  INFO(first.stats.message);
  CHECK(first.stats.status == MpcStatus::kNumericalError);
  CHECK(first.stats.fallback == MpcFallback::kBrakeInLane);  // no previous plan to shift
  CHECK(first.first_input.steering_rad == 0.0);
  CHECK(first.first_input.accel_mps2 == -s.fallback_decel_mps2);
  // After a good solve, the next failing one shifts that plan instead.
  const ConstantLaneReference ok(0.0, 25.0);
  REQUIRE(IsSolved(mpc.Solve(0.1, mpc.StateVector(x0), {}, ok, {}).stats.status));
  const MpcSolution second = mpc.Solve(0.2, mpc.StateVector(x0), {}, NanReference(), {});
  CHECK_FALSE(IsSolved(second.stats.status));
  CHECK(second.stats.fallback == MpcFallback::kShiftedPlan);
  CHECK(std::isfinite(second.first_input.steering_rad));
  CHECK(std::isfinite(second.first_input.accel_mps2));
}

TEST_CASE("faults: a CVODE failure stops the episode with its message and summary.json says so", "[integration][reliability]") {
  ComparisonOptions o;
  o.episode.plant.cvode.max_steps = 1;  // CVODE cannot reach the end of a 0.1 s period in one step
  const VariantRun run = RunVariant(Tiny(), "cv", o);
  CHECK_FALSE(run.episode.completed);
  CHECK(run.episode.termination == "plant-failure");
  CHECK_THAT(run.episode.status, Catch::StartsWith("plant: "));
  CHECK(run.metrics.termination == "plant-failure");
  test::TempDir dir("cvode");
  WriteVariantOutputs((dir.path() / "run").string(), Tiny(), run, o);
  const nlohmann::json j = nlohmann::json::parse(test::ReadAll(dir.path() / "run" / "summary.json"));
  CHECK(j["termination"] == "plant-failure");
  CHECK(j["completed"] == false);
  CHECK(j["metrics"]["termination"] == "plant-failure");
  CHECK_THAT(j["status"].get<std::string>(), Catch::Contains("plant: "));
}

namespace {
/// Steers hard left at constant speed: drives off the road's left edge within a few seconds.
class SteerOffRoad final : public EgoController {
 public:
  std::string name() const override { return "steer-off-road"; }
  ControlInput Step(const EgoObservation&) override {
    ControlInput u;
    u.steering_rad = 0.05;
    return u;
  }
};
}  // namespace

TEST_CASE("faults: the ego leaving the road ends the episode, and the record says when", "[integration][reliability]") {
  Scenario s = Tiny();
  s.duration_s = 10.0;
  SteerOffRoad c;
  const EpisodeResult r = RunEpisode(s, c);
  CHECK(r.left_road);
  CHECK_FALSE(r.completed);
  CHECK(r.termination == "left-road");
  CHECK_THAT(r.status, Catch::Contains("left the road at t = "));
  CHECK(r.simulated_s < s.duration_s);
  const nlohmann::json j = EpisodeSummaryJson(s, r);
  CHECK(j["termination"] == "left-road");
  CHECK(j["left_road"] == true);

  EpisodeOptions keep_going;
  keep_going.stop_on_leaving_road = false;
  const EpisodeResult r2 = RunEpisode(s, c, keep_going);
  CHECK(r2.left_road);
  CHECK(r2.termination == "completed");
  CHECK(r2.simulated_s == Approx(s.duration_s));
}

TEST_CASE("faults: simulate's summary.json records the termination and the fault counts", "[integration][reliability]") {
  test::TempDir dir("simulate");
  test::WriteText(dir.path() / "tiny.json", kTinyScenario);
  const auto r = test::RunCli(dir.path(), {"simulate", "--scenario", "tiny.json", "--variant", "cv", "--out", "out", "--quiet"});
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const nlohmann::json top = nlohmann::json::parse(test::ReadAll(dir.path() / "out" / "summary.json"));
  const auto& m = top["scenarios"]["tiny-faults"]["cv"];
  CHECK(m["termination"] == "completed");
  CHECK(m["mpc_faults"].is_object());
  CHECK(m["prediction_fault_steps"] == 0);
  const nlohmann::json run = nlohmann::json::parse(test::ReadAll(dir.path() / "out" / "tiny-faults" / "cv" / "summary.json"));
  CHECK(run["termination"] == "completed");
  CHECK(run["left_road"] == false);
}
