// The MPC variants in short closed loops of both paper scenarios: every variant completes
// without collision, the lane change is made, braking starts earlier with the oracle than with
// constant velocity, results are deterministic, and the metrics are consistent with the series.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "experiment/metrics_json.hpp"
#include "safelane/experiment/comparison.hpp"

using namespace safelane;
namespace fs = std::filesystem;

namespace {

// The paper scenarios, shortened so that each variant runs in a few seconds: the lane change
// keeps its 2 s target-lane request and ends at 12 s; the truck brakes at 4 s instead of 15 s.
Scenario ShortLaneChange() {
  Scenario s = BuiltinScenario("lane-change");
  s.duration_s = 12.0;
  return s;
}
Scenario ShortEmergencyBraking() {
  Scenario s = BuiltinScenario("emergency-braking");
  double first = 1e9;
  for (const ScriptedEvent& e : s.events) first = std::min(first, e.time_s);
  for (ScriptedEvent& e : s.events) e.time_s += 4.0 - first;
  s.duration_s = 14.0;
  return s;
}

// Solver trouble is rare: the MPC falls back (shifted plan) on a few steps at most when a
// prediction jumps; a broken NLP fails on most steps. 5 % separates the two.
constexpr double kMaxFallbackShare = 0.05;

ComparisonOptions Options() {
  ComparisonOptions o;
  o.models = "ngsim";  // shipped with the repository
  return o;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The CSV without the solve-time column (wall-clock time, the only non-deterministic field),
// found by its header name.
std::string WithoutTimings(const std::string& csv) {
  std::istringstream in(csv);
  std::ostringstream out;
  long solve_column = -1;
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (solve_column < 0) {
      const auto it = std::find(cells.begin(), cells.end(), "solve_ms");
      REQUIRE(it != cells.end());
      solve_column = it - cells.begin();
    }
    cells.erase(cells.begin() + solve_column);
    for (const auto& c : cells) out << c << ',';
    out << '\n';
  }
  return out.str();
}

}  // namespace

TEST_CASE("every MPC variant changes lanes without collision", "[integration][closed_loop]") {
  const Scenario s = ShortLaneChange();
  const Highway road(s.road);
  for (const std::string& v : VariantNames()) {
    INFO("variant " << v);
    const VariantRun run = RunVariant(s, v, Options());
    CHECK(run.episode.completed);
    CHECK_FALSE(run.metrics.collision);
    CHECK(run.steps.size() == 120);
    CHECK(run.metrics.fallbacks <= kMaxFallbackShare * run.steps.size());
    // From the 2 s request on, the decision layer is after the target lane: changing, or
    // waiting for a gap that the predictions say is safe (the oracle sees the lag car speed up).
    for (const StepRecord& r : run.steps) {
      if (r.t_s < 2.0) CHECK(r.decision == "keep-lane");
      if (r.t_s >= 2.0 && r.lane == 2) CHECK(r.decision != "keep-lane");
      if (r.fallback != "none") CHECK(r.mpc_status != "solved");  // a fallback is always a solver outcome
    }
  }
}

TEST_CASE("oracle-MPC completes the lane change into lane 3", "[integration][closed_loop]") {
  Scenario s = BuiltinScenario("lane-change");
  const VariantRun run = RunVariant(s, "oracle", Options());
  REQUIRE(std::isfinite(run.metrics.lane_change_completion_s));
  CHECK(run.steps.back().lane == 3);
  CHECK(std::abs(run.steps.back().ego.y_m - Highway(s.road).LaneCenterY(3)) < 0.3);
}

TEST_CASE("every MPC variant brakes behind the truck without collision", "[integration][closed_loop]") {
  const Scenario s = ShortEmergencyBraking();
  double oracle_first_brake = NAN, cv_first_brake = NAN;
  for (const std::string& v : VariantNames()) {
    INFO("variant " << v);
    const VariantRun run = RunVariant(s, v, Options());
    CHECK(run.episode.completed);
    CHECK_FALSE(run.metrics.collision);
    CHECK(run.metrics.max_decel_mps2 > 1.0);  // it did slow down for the truck
    CHECK(run.metrics.min_gap_m > 0.0);
    // Confined to its lane (the default), it brakes behind the truck instead of swerving past
    // it: the centre stays within lane 2's corridor (half lane - half width + overhang) plus the
    // plant's allowed deviation from the plan.
    const MpcControllerOptions c;
    const double ego_width_m = VehicleParameters::Bmw320i().geometry.width_m;  // the scenario's ego ("bmw-320i")
    const double corridor_m = 0.5 * Highway(s.road).lane_width_m() - 0.5 * ego_width_m + c.decision.lane_overhang_m;
    double max_offset_m = 0.0;
    for (const StepRecord& r : run.steps) max_offset_m = std::max(max_offset_m, std::abs(r.ego.y_m));
    CHECK(max_offset_m <= corridor_m + LaneChangeDecision::kLaneDeviationTolerance_m);
    double first = NAN;
    for (const StepRecord& r : run.steps)
      if (r.command.accel_mps2 < -1.0) {
        first = r.t_s;
        break;
      }
    if (v == "oracle") oracle_first_brake = first;
    if (v == "cv") cv_first_brake = first;
  }
  // The oracle knows the truck brakes and starts braking no later than constant velocity does.
  REQUIRE(std::isfinite(oracle_first_brake));
  REQUIRE(std::isfinite(cv_first_brake));
  CHECK(oracle_first_brake <= cv_first_brake);
}

TEST_CASE("a lane change the MPC turns back from is aborted, not completed in a lane it is leaving", "[integration][closed_loop]") {
  // Lane-change family member 22, CV-MPC: the target-lane leader brakes after the ego crossed the
  // marking, and the MPC (full Gipps distance) heads back to lane 2. Completing the change there
  // confined it to lane 3 while moving out of it at 2 m/s: 7 fallback steps (commit 36d681a).
  // Without car following, as found: with it the reference slows for that leader during the
  // change and the MPC does not turn back.
  // The crossing came before the turn-back: this is the rule before the point of no return,
  // tested with the commitment off (the next test has it on).
  const Scenario s = SampleScenario(BuiltinScenario("lane-change"), 22);
  ComparisonOptions o = Options();
  o.controller.decision.follow_leader = false;
  o.controller.decision.commit_after_crossing = false;
  const VariantRun run = RunVariant(s, "cv", o);
  CHECK_FALSE(run.metrics.collision);
  CHECK(run.metrics.fallbacks == 0);
  CHECK(std::count_if(run.steps.begin(), run.steps.end(), [](const StepRecord& r) { return r.decision == "aborted"; }) >= 1);
}

TEST_CASE("a change aborted while the car moves toward the target lane keeps a feasible corridor", "[integration][closed_loop]") {
  // Lane-change family member 19, LSTM-MPC: the change is aborted at 4.2 s with the car 1.47 m
  // left of lane 2's centre and moving left at about 1 m/s. A corridor of lane 2 alone (its
  // centre bound 1.28 m) could not be kept with that lateral speed: Ipopt reported the solve
  // infeasible and the shifted plan served that step. The corridor now counts the lanes the
  // body reaches before it can stop its lateral motion.
  const Scenario s = SampleScenario(BuiltinScenario("lane-change"), 19);
  ComparisonOptions o = Options();
  o.models = "sim";  // the Monte-Carlo runs' networks (also shipped)
  // The following gap of the episode recorded above (with the default 0.6 s margin the car
  // follows farther back and the change is not aborted).
  o.controller.decision.follow_time_margin_s = 0.0;
  const VariantRun run = RunVariant(s, "lstm", o);
  CHECK_FALSE(run.metrics.collision);
  CHECK(std::count_if(run.steps.begin(), run.steps.end(), [](const StepRecord& r) { return r.decision == "aborted"; }) >= 1);
  CHECK(run.metrics.fallbacks == 0);
}

TEST_CASE("closed-loop results are deterministic for a seed", "[integration][closed_loop]") {
  const Scenario s = SampleScenario(ShortEmergencyBraking(), 7);
  const fs::path dir = fs::temp_directory_path() / "safelane-closed-loop-determinism";
  fs::remove_all(dir);
  const ComparisonOptions o = Options();
  for (const char* tag : {"a", "b"}) WriteVariantOutputs((dir / tag).string(), s, RunVariant(s, "cv", o), o);
  const std::string a = Slurp(dir / "a" / "timeseries.csv"), b = Slurp(dir / "b" / "timeseries.csv");
  CHECK(a.size() > 1000);
  CHECK(WithoutTimings(a) == WithoutTimings(b));
  CHECK(Slurp(dir / "a" / "agents.csv") == Slurp(dir / "b" / "agents.csv"));
  fs::remove_all(dir);
}

TEST_CASE("episode metrics agree with the per-step series", "[integration][closed_loop]") {
  const VariantRun run = RunVariant(ShortEmergencyBraking(), "cv", Options());
  double max_rai = 0, min_gap = INFINITY, max_dec = 0;
  for (const StepRecord& r : run.steps) {
    max_rai = std::max(max_rai, r.rai_gap_actual);
    if (std::isfinite(r.gap_m)) min_gap = std::min(min_gap, r.gap_m);
    max_dec = std::max(max_dec, -r.command.accel_mps2);
    CHECK(r.rai_gap_actual >= 0.0);
    CHECK(r.rai_gap_actual <= 1.0);
  }
  CHECK(run.metrics.max_rai_gap == max_rai);
  CHECK(run.metrics.min_gap_m == min_gap);
  CHECK(run.metrics.max_decel_mps2 == max_dec);
  // Surrogate measures, deadline accounting and chatter from the same series.
  double min_thw = INFINITY, max_drac = 0;
  int over_half = 0, over_full = 0, sign_changes = 0, last_sign = 0;
  for (std::size_t k = 0; k < run.steps.size(); ++k) {
    const StepRecord& r = run.steps[k];
    min_thw = std::min(min_thw, r.thw_s);
    max_drac = std::max(max_drac, r.drac_mps2);
    over_half += r.solve_ms > 50.0 ? 1 : 0;  // the 0.1 s control period
    over_full += r.solve_ms > 100.0 ? 1 : 0;
    if (k == 0) continue;
    const double jerk = (r.command.accel_mps2 - run.steps[k - 1].command.accel_mps2) / 0.1;
    const int sign = std::abs(jerk) <= kChatterDeadband_mps3 ? 0 : jerk > 0 ? 1 : -1;
    if (sign != 0 && last_sign != 0 && sign != last_sign) ++sign_changes;
    if (sign != 0) last_sign = sign;
  }
  CHECK(std::isfinite(min_thw));  // the truck ahead is the relevant vehicle throughout
  CHECK(run.metrics.min_thw_s == min_thw);
  CHECK(run.metrics.max_drac_mps2 == max_drac);
  CHECK(max_drac > 0.0);  // the ego closes on the braking truck
  CHECK(run.metrics.steps_over_half_period == over_half);
  CHECK(run.metrics.steps_over_period == over_full);
  CHECK(run.metrics.solve_ms_p999 >= run.metrics.solve_ms_p99);
  CHECK(run.metrics.solve_ms_p999 <= run.metrics.solve_ms_max);
  // The hardest step by iterations (the first of them) and the slowest by wall time.
  const auto hardest = std::max_element(run.steps.begin(), run.steps.end(),
                                        [](const StepRecord& a, const StepRecord& b) { return a.iterations < b.iterations; });
  CHECK(run.metrics.iterations_max == hardest->iterations);
  CHECK(run.metrics.iterations_max_t_s == hardest->t_s);
  CHECK(std::any_of(run.steps.begin(), run.steps.end(), [&](const StepRecord& r) {
    return r.t_s == run.metrics.slowest_step_t_s && r.solve_ms == run.metrics.solve_ms_max;
  }));
  const double duration = run.steps.back().t_s - run.steps.front().t_s;
  CHECK(run.metrics.jerk_sign_changes_per_s == Approx(sign_changes / duration));
  CHECK(run.metrics.distance_m == Approx(run.steps.back().ego.x_m - run.steps.front().ego.x_m));
  const nlohmann::json j = MetricsJson(run.metrics);
  for (const char* key : {"collision", "max_rai_gap", "mean_rai_gap", "min_gap_m", "min_ttc_s", "max_decel_mps2",
                          "rms_jerk_mps3", "solve_ms_median", "solve_ms_p99", "fallbacks", "solve_ms_p999",
                          "steps_over_half_period", "steps_over_period", "lane_change_outcome", "time_lost_s",
                          "min_thw_s", "max_drac_mps2", "jerk_sign_changes_per_s", "iterations_max",
                          "iterations_max_t_s", "slowest_step_t_s", "lane_change_tracking_rms_m",
                          "lane_change_tracking_max_m"})
    CHECK(j.contains(key));
}

TEST_CASE("unknown variants and model sets are rejected by name", "[integration][closed_loop]") {
  CHECK_THROWS_WITH(VariantPredictorName("lstmx", "sim"), Catch::Contains("variant"));
  ComparisonOptions o;
  o.models = "imagenet";
  CHECK_THROWS_WITH(o.Validate(), Catch::Contains("comparison.models"));
}

TEST_CASE("a car following a truck rests at the safe distance instead of pressing against it", "[integration][closed_loop]") {
  // Emergency-braking member 14, NIO-MPC, before the truck brakes (the first 14 s): with the
  // desired speed as its reference the plan pushes against the keep-behind constraint at the
  // horizon's end, touching it at the stages where the network's forecast wiggles, and a step
  // costs 10 Ipopt iterations at a forecast refresh and 5 between (commit ec64407). With the
  // following speed the constraint rests inactive: the steps end in a few iterations, and the
  // gap kept is at least as long.
  const Scenario s = SampleScenario(BuiltinScenario("emergency-braking"), 14);
  ComparisonOptions o = Options();
  o.models = "sim";
  auto calm = [&](bool follow) {
    o.controller.decision.follow_leader = follow;
    const VariantRun run = RunVariant(s, "nio", o);
    std::vector<int> iterations;
    double min_gap = 1e9;
    for (const StepRecord& r : run.steps)
      if (r.t_s < 14.0) {
        iterations.push_back(r.iterations);
        min_gap = std::min(min_gap, r.gap_m);
      }
    std::sort(iterations.begin(), iterations.end());
    return std::make_pair(iterations[iterations.size() / 2], min_gap);
  };
  const auto [pressing_iterations, pressing_gap] = calm(false);
  const auto [resting_iterations, resting_gap] = calm(true);
  INFO("median iterations " << pressing_iterations << " -> " << resting_iterations << ", min gap " << pressing_gap << " -> " << resting_gap);
  CHECK(pressing_iterations >= 4);
  CHECK(resting_iterations <= 2);
  CHECK(resting_gap >= pressing_gap);
}

TEST_CASE("real-time mode: every step the deadline stops is recorded with its status and fallback", "[integration][closed_loop]") {
  // A deadline every solve misses (Ipopt's iteration 0 ends after it): each step returns a
  // deadline iterate, a shifted plan or the braking fallback, and says which.
  constexpr double kAlwaysLate_s = 1e-9;
  ComparisonOptions o = Options();
  o.controller.mpc.ipopt.real_time.enabled = true;
  o.controller.mpc.ipopt.real_time.deadline_s = kAlwaysLate_s;
  REQUIRE(o.controller.mpc.ipopt.DependsOnWallClock());
  const VariantRun run = RunVariant(ShortEmergencyBraking(), "cv", o);
  REQUIRE_FALSE(run.steps.empty());
  std::map<std::string, int> kinds;
  for (const StepRecord& r : run.steps) {
    INFO("t = " << r.t_s << ": " << r.mpc_status << " / " << r.fallback);
    CHECK(r.mpc_status == "time_limit");
    CHECK((r.fallback == "deadline_iterate" || r.fallback == "shifted_plan" || r.fallback == "brake_in_lane"));
    ++kinds[r.fallback];
  }
  const int steps = static_cast<int>(run.steps.size());
  CHECK(run.metrics.unsolved == steps);
  CHECK(run.metrics.fallbacks == steps);
  CHECK(run.metrics.mpc_faults.at("time_limit") == steps);
  CHECK(run.metrics.fallback_kinds == kinds);
  CHECK(kinds["deadline_iterate"] > 0);  // the cold roll-out at the first step is a usable plan
}
