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
  // reached at t = 1.30 s. A target-lane vehicle is checked from the start of the change,
  // whether or not the bodies overlap yet (the cubic planner's roles): the change may start at
  // 1.30 s, so the first delay of the 0.5 s steps that is safe is 1.5 s.
  const std::vector<VehicleTrack> traffic = {ConstantSpeedTrack(3, 0.0, 3.75, 25.0)};
  const LearnedPlanCorrection c = CorrectLearnedPlan(Quintic(), Request(), traffic, cubic);
  CHECK(c.undelayed.margin_m < 0.0);
  CHECK(c.outcome == LearnedPlanOutcome::kLearnedDelayed);
  CHECK(c.start_delay_s == 1.5);
  CHECK(c.used.margin_m >= 0.0);
  CHECK(c.delays_tried == 4);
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

TEST_CASE("learned plan correction: a plan that slides past a slow target-lane car and cuts in fails", "[lc_correction]") {
  const LaneChangePlanner cubic;
  // 14 m ahead in the target lane at 5 m/s: the ego at 20 m/s passes it at t = 0.93 s, while
  // the quintic over 4 s overlaps its lane only after about 2.1 s, when it is 17 m behind (safe
  // for a follower at 5 m/s). The cubic planner's roles check it from the start, in its order:
  // ahead by 14 - 15 t while the ego follows it; the worst sample is t = 0.9 s, 0.5 m ahead.
  const LearnedLaneChangePlan slow = Quintic(4.0);
  const std::vector<VehicleTrack> traffic = {ConstantSpeedTrack(9, 14.0, 3.75, 5.0)};
  const LearnedPlanMargin m = CheckLearnedPlan(slow, Request(), cubic.highway(), traffic, cubic.safe_distance_model(), 0.0);
  const double d_safe = cubic.safe_distance_model().Distance(20.0, 5.0, 4.508, 4.508);
  CHECK(m.margin_m == Approx(0.5 - d_safe).margin(1e-9));
  CHECK(m.critical_time_s == Approx(0.9).margin(1e-9));
  CHECK(m.critical_obstacle_id == 9);
}

TEST_CASE("the learned reference: road-frame position and exact derivatives", "[lc_correction]") {
  LearnedLaneChangePlan p = Quintic(3.0, 12);
  for (int k = 0; k < 12; ++k) p.longitudinal_residual_m[static_cast<std::size_t>(k)] = -0.3 * (k + 1);
  const TrajectoryPoint start{10.0, 100.0, 0.2, 0.0, 20.0, 0.0};
  const LearnedLaneChangeReference ref(p, start, 3.75, 0.5);
  // Straight at 20 m/s before the delayed start, the target's centre after the end.
  CHECK(ref.Sample(10.3).x_m == Approx(106.0).margin(1e-12));
  CHECK(ref.Sample(10.3).y_m == Approx(0.2).margin(1e-12));
  CHECK(ref.lane_change_end_time_s() == Approx(13.5));
  CHECK(ref.Sample(14.0).y_m == Approx(0.2 + 3.55 * p.lateral_fraction.back()).margin(1e-12));
  // Heading, speed and lateral acceleration and jerk against central differences of the
  // position (step 1e-4 s: the truncation error of a cubic's differences is O(h^2) ~ 1e-8).
  const double h = 1e-4;
  for (double t = 10.6; t < 13.5; t += 0.37) {
    const ReferencePoint q = ref.Sample(t), a = ref.Sample(t - h), b = ref.Sample(t + h);
    const double xt = (b.x_m - a.x_m) / (2 * h), yt = (b.y_m - a.y_m) / (2 * h);
    CHECK(q.heading_rad == Approx(std::atan2(yt, xt)).margin(1e-6));
    CHECK(q.speed_mps == Approx(std::hypot(xt, yt)).margin(1e-6));
    CHECK(q.lateral_accel_mps2 == Approx((b.y_m - 2 * q.y_m + a.y_m) / (h * h)).margin(1e-4));
    CHECK(q.lateral_jerk_mps3 == Approx((b.lateral_accel_mps2 - a.lateral_accel_mps2) / (2 * h)).margin(1e-5));
  }
}
