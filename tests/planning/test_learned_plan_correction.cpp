// The rule-based check and correction of a learned lane-change plan
// (planning/learned_plan_correction.hpp) on the default three-lane road (3.75 m lanes; the ego
// in lane 2 at y = 0, 20 m/s, changing to lane 3 at y = 3.75): closed-form margins, a delay
// that makes the plan safe, the fallback to the cubic planner, a gap nothing makes safe.
#include <catch2/catch.hpp>

#include "safelane/planning/learned_plan_correction.hpp"

using namespace safelane;

namespace {

// A minimum-jerk change of 2 s on 20 points, no longitudinal residual.
LearnedLaneChangePlan Quintic(double duration_s = 2.0, int K = 20) {
  LearnedLaneChangePlan p;
  p.duration_s = duration_s;
  for (int k = 1; k <= K; ++k) {
    const double s = static_cast<double>(k) / K;
    p.lateral_fraction.push_back(s * s * s * (10.0 - 15.0 * s + 6.0 * s * s));
    p.longitudinal_residual_m.push_back(0.0);
  }
  return p;
}

LaneChangeRequest Request() {
  LaneChangeRequest r;
  r.ego = {0.0, 0.0, 0.0, 0.0, 20.0, 0.0};
  r.source_lane = 2;
  r.target_lane = 3;
  return r;
}

// Gipps with body lengths (safety/gipps.hpp defaults) at equal speeds v: v tau + L + d0.
constexpr double kSafeAt20_m = 20.0 * 0.6 + 4.508 + 2.0;

}  // namespace

TEST_CASE("learned plan correction: a free road keeps the learned plan", "[lc_correction]") {
  const LaneChangePlanner cubic;
  const LearnedPlanCorrection c = CorrectLearnedPlan(Quintic(), Request(), {}, cubic);
  CHECK(c.outcome == LearnedPlanOutcome::kLearned);
  CHECK(c.start_delay_s == 0.0);
  CHECK(std::isinf(c.undelayed.margin_m));
  CHECK(c.delays_tried == 1);
  CHECK_FALSE(c.cubic.has_value());
}

TEST_CASE("learned plan correction: the margin against a target-lane leader in closed form", "[lc_correction]") {
  const LaneChangePlanner cubic;
  // 15 m ahead (centres) in the target lane at the ego's speed: once the bodies overlap
  // laterally the centre distance is 15 m against the Gipps distance 18.508 m, at every instant.
  const std::vector<VehicleTrack> traffic = {ConstantSpeedTrack(7, 15.0, 3.75, 20.0)};
  const LearnedPlanMargin m = CheckLearnedPlan(Quintic(), Request(), cubic.highway(), traffic, cubic.safe_distance_model(), 0.0);
  CHECK(m.margin_m == Approx(15.0 - kSafeAt20_m).margin(1e-9));
  CHECK(m.critical_obstacle_id == 7);
  // 25 m ahead: safe by 6.492 m.
  const std::vector<VehicleTrack> far = {ConstantSpeedTrack(7, 25.0, 3.75, 20.0)};
  CHECK(CheckLearnedPlan(Quintic(), Request(), cubic.highway(), far, cubic.safe_distance_model(), 0.0).margin_m ==
        Approx(25.0 - kSafeAt20_m).margin(1e-9));
  // A vehicle two lanes over never overlaps the ego.
  const std::vector<VehicleTrack> lane1 = {ConstantSpeedTrack(8, 5.0, -3.75, 20.0)};
  CHECK(std::isinf(CheckLearnedPlan(Quintic(), Request(), cubic.highway(), lane1, cubic.safe_distance_model(), 0.0).margin_m));
  // Nothing makes a gap at the same speed safe: no delay, and the cubic rejects it too.
  const LearnedPlanCorrection c = CorrectLearnedPlan(Quintic(), Request(), traffic, cubic);
  CHECK(c.outcome == LearnedPlanOutcome::kRejected);
  CHECK(c.delays_tried == 9);  // 0, 0.5, ..., 4 s
  REQUIRE(c.cubic.has_value());
  CHECK_FALSE(c.cubic->accepted());
}

TEST_CASE("learned plan correction: a delay lets a faster target-lane vehicle pass", "[lc_correction]") {
  const LaneChangePlanner cubic;
  // Alongside at 25 m/s: it is 5 t ahead, and the Gipps distance is its floor L + d0 = 6.508 m,
  // reached at t = 1.30 s. The bodies overlap once f > (3.75 - 1.61) / 3.75 = 0.571, about
  // 1.03 s into the 2 s quintic: too soon undelayed, after 1.30 s with a 0.5 s delay.
  const std::vector<VehicleTrack> traffic = {ConstantSpeedTrack(3, 0.0, 3.75, 25.0)};
  const LearnedPlanCorrection c = CorrectLearnedPlan(Quintic(), Request(), traffic, cubic);
  CHECK(c.undelayed.margin_m < 0.0);
  CHECK(c.outcome == LearnedPlanOutcome::kLearnedDelayed);
  CHECK(c.start_delay_s == 0.5);
  CHECK(c.used.margin_m >= 0.0);
  CHECK(c.delays_tried == 2);
  // Without delays the change falls back to the cubic planner, which finds its own (delayed) plan.
  LearnedPlanCorrectionOptions no_delay;
  no_delay.max_start_delay_s = 0.0;
  const LearnedPlanCorrection f = CorrectLearnedPlan(Quintic(), Request(), traffic, cubic, no_delay);
  CHECK(f.outcome == LearnedPlanOutcome::kCubicFallback);
  REQUIRE(f.cubic.has_value());
  CHECK(f.cubic->accepted());
  CHECK(f.cubic->min_safety_margin_m >= 0.0);
  // And without the fallback it is rejected.
  no_delay.fallback_to_cubic = false;
  CHECK(CorrectLearnedPlan(Quintic(), Request(), traffic, cubic, no_delay).outcome == LearnedPlanOutcome::kRejected);
}
