// What a reviewer would reject in a closed loop, as tests (docs/closed-loop.md, "Plausibility"):
// a lane change undone after the car crossed the marking, commands that zigzag from step to
// step, a lane change that neither completes nor says why; and the same over seeded members of
// both randomised families, every variant.
#include <catch2/catch.hpp>
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "safelane/experiment/comparison.hpp"

using namespace safelane;

namespace {

// The same seeds for every variant (paired episodes): members 1..kFamilyMembers.
constexpr int kFamilyMembers = 24;
// Chatter: sign changes of the command's first difference per second. Before the observer
// sampled at the control rate, LSTM-, NIO- and CV-MPC reached 1.2-3.1 /s in the base emergency
// braking (a 0.2 s zigzag) against the oracle's 0.12; at 10 Hz 0.04-0.36 /s. 1 /s separates them.
constexpr double kMaxJerkSignChangesPerSecond = 1.0;
// The RMS of the command's second difference, against the oracle's in the same episode: 4.6-9.2x
// with the zigzag, 1.3-2.7x without (base emergency braking). 3x separates them.
constexpr double kMaxSecondDifferenceRatio = 3.0;

bool ReturnedAfterCrossing(const VariantRun& run, int source_lane, int target_lane) {
  bool crossed = false;
  for (const StepRecord& s : run.steps) {
    if (s.lane == target_lane) crossed = true;
    if (crossed && s.lane == source_lane) return true;
  }
  return false;
}

}  // namespace

TEST_CASE("a lane change past the marking is completed, not undone (base lane change, NIO-MPC)", "[integration][closed_loop]") {
  // NIO-MPC entered lane 3 at 4.2 s and drove back into lane 2 from 6 s when aborts were allowed
  // until the change completed; committed, it brakes behind the target-lane leader instead.
  const Scenario s = BuiltinScenario("lane-change");
  ComparisonOptions o;
  // The following gap of the episode described (with the default 0.6 s margin NIO-MPC follows
  // farther back and the change is not undone even without the rule).
  o.controller.decision.follow_time_margin_s = 0.0;
  const VariantRun committed = RunVariant(s, "nio", o);
  CHECK_FALSE(ReturnedAfterCrossing(committed, s.ego.lane, s.ego.target_lane));
  CHECK(committed.metrics.lane_change_reversals == 0);
  CHECK(committed.metrics.lane_change_completed);
  CHECK(committed.metrics.lane_change_outcome == "completed");
  CHECK_FALSE(committed.metrics.collision);
  CHECK(committed.metrics.fallbacks == 0);
  // The step that crossed is recorded as the point of no return, and no abort follows it.
  const auto at_commit = std::find_if(committed.steps.begin(), committed.steps.end(),
                                      [](const StepRecord& r) { return r.decision_rule == "committed"; });
  REQUIRE(at_commit != committed.steps.end());
  // Committed no later than the centre's crossing of the marking.
  const auto first_in_target = std::find_if(committed.steps.begin(), committed.steps.end(),
                                            [&](const StepRecord& r) { return r.lane == s.ego.target_lane; });
  REQUIRE(first_in_target != committed.steps.end());
  CHECK(at_commit <= first_in_target);
  CHECK(std::none_of(at_commit, committed.steps.end(), [](const StepRecord& r) { return r.decision == "aborted"; }));

  // Without the rule the same episode is undone (the test fails when the rule is removed).
  o.controller.decision.commit_after_crossing = false;
  const VariantRun free = RunVariant(s, "nio", o);
  CHECK(ReturnedAfterCrossing(free, s.ego.lane, s.ego.target_lane));
  CHECK(free.metrics.lane_change_reversals >= 1);
  CHECK_FALSE(free.metrics.lane_change_completed);
  CHECK(free.metrics.lane_change_outcome == "reversed");
}

TEST_CASE("a committed change whose target-lane leader brakes is resolved by braking (member 22, CV-MPC)", "[integration][closed_loop]") {
  // Without car following the MPC turned back after the crossing (the previous test file's
  // abort case); committed, it stays in lane 3 and keeps its distance without a fallback.
  const Scenario s = SampleScenario(BuiltinScenario("lane-change"), 22);
  ComparisonOptions o;
  o.models = "ngsim";
  o.controller.decision.follow_leader = false;
  const VariantRun run = RunVariant(s, "cv", o);
  CHECK_FALSE(ReturnedAfterCrossing(run, s.ego.lane, s.ego.target_lane));
  CHECK(run.metrics.lane_change_completed);
  CHECK_FALSE(run.metrics.collision);
  CHECK(run.metrics.fallbacks == 0);
}

TEST_CASE("commands do not zigzag between fresh and aged forecasts (base emergency braking)", "[integration][closed_loop]") {
  const Scenario s = BuiltinScenario("emergency-braking");
  ComparisonOptions o;
  const double oracle_d2 = RunVariant(s, "oracle", o).metrics.accel_second_difference_rms_mps2;
  REQUIRE(oracle_d2 > 0.0);
  for (const char* v : {"lstm", "nio", "cv"}) {
    INFO(v);
    const EpisodeMetrics m = RunVariant(s, v, o).metrics;
    CHECK(m.jerk_sign_changes_per_s <= kMaxJerkSignChangesPerSecond);
    CHECK(m.accel_second_difference_rms_mps2 <= kMaxSecondDifferenceRatio * oracle_d2);
  }
  // Observed at the networks' 5 Hz instead of the control rate, LSTM-MPC zigzags again.
  o.episode.observer.sample_period_s = 0.2;
  o.episode.observer.history_length = 16;
  const EpisodeMetrics aged = RunVariant(s, "lstm", o).metrics;
  CHECK(aged.jerk_sign_changes_per_s > kMaxJerkSignChangesPerSecond);
  CHECK(aged.accel_second_difference_rms_mps2 > kMaxSecondDifferenceRatio * oracle_d2);
}

TEST_CASE("plausibility over the lane-change family: no reversal, every change completed or explained", "[integration][closed_loop][plausibility]") {
  const Scenario base = BuiltinScenario("lane-change");
  const std::set<std::string> outcomes = {"completed", "reversed", "aborted", "not-started", "unfinished"};
  for (int member = 1; member <= kFamilyMembers; ++member) {
    const Scenario s = SampleScenario(base, member);
    for (const std::string& v : VariantNames()) {
      INFO("member " << member << ", " << v << "-MPC");
      const VariantRun run = RunVariant(s, v, ComparisonOptions{});
      CHECK_FALSE(ReturnedAfterCrossing(run, s.ego.lane, s.ego.target_lane));
      CHECK(run.metrics.lane_change_reversals == 0);
      CHECK(outcomes.count(run.metrics.lane_change_outcome) == 1);
      CHECK(run.metrics.lane_change_completed == (run.metrics.lane_change_outcome == "completed"));
      CHECK(run.metrics.jerk_sign_changes_per_s <= kMaxJerkSignChangesPerSecond);
      if (v == "lstm") CHECK_FALSE(run.metrics.collision);
    }
  }
}


TEST_CASE("plausibility over the emergency-braking family: smooth commands, no LSTM-MPC collision", "[integration][closed_loop][plausibility]") {
  const Scenario base = BuiltinScenario("emergency-braking");
  for (int member = 1; member <= kFamilyMembers; ++member) {
    const Scenario s = SampleScenario(base, member);
    // The second difference is left out here: over the family it is dominated by the braking
    // onset (a command going from -0.1 to -4.2 m/s^2 in 0.3 s when a predictor sees the truck
    // brake late), not by chatter; the sign changes count only the zigzag.
    for (const std::string& v : VariantNames()) {
      INFO("member " << member << ", " << v << "-MPC");
      const EpisodeMetrics m = RunVariant(s, v, ComparisonOptions{}).metrics;
      CHECK(m.jerk_sign_changes_per_s <= kMaxJerkSignChangesPerSecond);
      if (v == "lstm") CHECK_FALSE(m.collision);
    }
  }
}

TEST_CASE("a car following with the time margin meets the leader's braking onset without a braking jump (member 31, CV-MPC)", "[integration][closed_loop]") {
  // At the Gipps distance itself (follow_time_margin_s 0) the keep-behind constraint binds the
  // moment the truck's forecast speed drops: CV-MPC's command fell from 0 to -3.1 m/s^2 in one
  // step at the onset (27 m/s^3). With the default margin the gap has room for the first
  // tenths of a second of the truck's braking, and the command ramps.
  const Scenario s = SampleScenario(BuiltinScenario("emergency-braking"), 31);
  REQUIRE(s.events.size() == 1);
  const double onset_s = s.events[0].time_s;
  const auto onset_jerk = [&](double margin_s) {
    ComparisonOptions o;
    o.controller.decision.follow_time_margin_s = margin_s;
    const VariantRun run = RunVariant(s, "cv", o);
    double worst = 0.0;
    for (std::size_t k = 1; k < run.steps.size(); ++k)
      if (run.steps[k].t_s >= onset_s && run.steps[k].t_s < onset_s + 1.0)
        worst = std::max(worst, std::abs(run.steps[k].command.accel_mps2 - run.steps[k - 1].command.accel_mps2) / s.time_step_s);
    return std::make_pair(worst, run.metrics);
  };
  const auto [at_safe_distance, m0] = onset_jerk(0.0);
  const auto [with_margin, m] = onset_jerk(LaneChangeDecisionOptions{}.follow_time_margin_s);
  INFO("largest jerk in the second after the onset: " << at_safe_distance << " -> " << with_margin << " m/s^3");
  CHECK(at_safe_distance > 15.0);
  CHECK(with_margin < 0.5 * at_safe_distance);
  // Not bought with risk: the margin keeps more distance.
  CHECK(m.min_thw_s > m0.min_thw_s);
  CHECK(m.max_rai_gap <= m0.max_rai_gap);
  CHECK_FALSE(m.collision);
}

TEST_CASE("squeezed between a braking leader and a follower, the ego brakes with the leader (member 159, LSTM-MPC)", "[integration][closed_loop]") {
  // Member 159: the ego is about to cross into lane 3 (committed at 4.3 s) when the leader there
  // brakes at 4.4 m/s^2 (from 4.5 s), with a car 28 m behind. With the follower's keep-out constraints in the NLP the MPC
  // eased off and accelerated at up to +2 m/s^2 toward the braking leader to keep the follower its
  // distance, then braked at -5.3 m/s^2; left to the follower's driver, it brakes from the start.
  const Scenario s = SampleScenario(BuiltinScenario("lane-change"), 159);
  const auto after_commit_max_accel = [&](const VariantRun& run) {
    const auto commit = std::find_if(run.steps.begin(), run.steps.end(),
                                     [](const StepRecord& r) { return r.decision_rule == "committed"; });
    REQUIRE(commit != run.steps.end());
    double max_accel = -1e9;
    int ignored_steps = 0;
    for (auto it = commit; it != run.steps.end() && it->t_s <= commit->t_s + 2.0; ++it) {
      max_accel = std::max(max_accel, it->command.accel_mps2);
      ignored_steps += it->followers_ignored > 0;
    }
    return std::make_pair(max_accel, ignored_steps);
  };
  ComparisonOptions o;
  const VariantRun run = RunVariant(s, "lstm", o);
  CHECK(run.metrics.lane_change_completed);
  CHECK_FALSE(run.metrics.collision);
  CHECK(run.metrics.fallbacks == 0);
  const auto [max_accel, ignored_steps] = after_commit_max_accel(run);
  CHECK(max_accel <= 0.0);
  CHECK(ignored_steps > 0);

  o.controller.decision.ignore_followers_in_lane = false;
  const VariantRun squeezed = RunVariant(s, "lstm", o);
  const auto [squeezed_max_accel, squeezed_ignored] = after_commit_max_accel(squeezed);
  CHECK(squeezed_max_accel > 1.0);
  CHECK(squeezed_ignored == 0);
}

TEST_CASE("the learned lane-change planner drives the base lane change (LSTM-MPC)", "[integration][closed_loop]") {
  // The decision layer's planner switch in the closed loop: the learned plan from the ego's
  // past, corrected against the forecasts, is what the MPC tracks, and the change completes.
  const Scenario s = BuiltinScenario("lane-change");
  ComparisonOptions o;
  o.controller.decision.lane_change_planner = LaneChangePlannerKind::kLstm;
  const VariantRun run = RunVariant(s, "lstm", o);
  CHECK_FALSE(run.metrics.collision);
  CHECK(run.metrics.lane_change_completed);
  CHECK(run.metrics.fallbacks == 0);
  const auto started = std::find_if(run.log.begin(), run.log.end(), [](const MpcStepLog& l) { return l.decision_rule == "started"; });
  REQUIRE(started != run.log.end());
  CHECK(started->plan_outcome == "learned");
  // Every call of the learned planner says what became of its plan; the cubic planner's never.
  for (const MpcStepLog& l : run.log)
    if (l.planner_ms > 0.0) CHECK_FALSE(l.plan_outcome.empty());
  const VariantRun cubic = RunVariant(s, "lstm", ComparisonOptions{});
  CHECK(std::all_of(cubic.log.begin(), cubic.log.end(), [](const MpcStepLog& l) { return l.plan_outcome.empty(); }));
  // Trackability: the tracking error of either planner's reference over the change, from the
  // steps that drove one; the MPC keeps within the lane's free room (0.9 m each side) of it.
  for (const VariantRun* r : {&run, &cubic}) {
    double sum = 0.0, worst = 0.0;
    int n = 0;
    for (const MpcStepLog& l : r->log)
      if (std::isfinite(l.reference_y_m)) {
        sum += (l.ego.y_m - l.reference_y_m) * (l.ego.y_m - l.reference_y_m);
        worst = std::max(worst, std::abs(l.ego.y_m - l.reference_y_m));
        ++n;
      }
    REQUIRE(n > 10);
    CHECK(r->metrics.lane_change_tracking_rms_m == Approx(std::sqrt(sum / n)));
    CHECK(r->metrics.lane_change_tracking_max_m == Approx(worst));
    CHECK(r->metrics.lane_change_tracking_max_m < 0.9);
  }
}
