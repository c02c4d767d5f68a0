// The human-vs-planned comparison on a synthetic human lane change with a known answer.
#include <catch2/catch.hpp>
#include <cmath>

#include "analysis/synthetic.hpp"
#include "safelane/analysis/planner_vs_drivers.hpp"
#include "safelane/core/error.hpp"

using namespace safelane;
using safelane::test::MakeTrack;
using safelane::test::Quintic;

namespace {
// The planner's figures come from the analytic path sampled just inside its ends: they match
// the closed forms up to rounding (the 1e-9 nudge inside the ends moves y'' by ~1e-9 relative).
constexpr double kClosedForm = 1e-7;
}  // namespace

TEST_CASE("PlanComfort of a cubic change from heading 0 is its closed form", "[unit][analysis]") {
  // Cubic with theta = 0: y'' = 6 W / x_f^2 (1 - 2 x / x_f), y''' = -12 W / x_f^3; at constant
  // speed v: peak |y_tt| = 6 W v^2 / x_f^2 (both ends), RMS = peak / sqrt(3) (linear in time),
  // |y_ttt| = 12 W v^3 / x_f^3 everywhere on the cubic.
  const double v = 20.0, W = 3.75;
  LaneChangePlannerParameters pp;
  pp.max_start_delay_s = 0.0;
  const LaneChangePlanner planner(pp);  // default highway: lanes 2 -> 3 are 3.75 m apart
  LaneChangeRequest req;
  req.ego.speed_mps = v;
  req.ego.y_m = 0.0;
  const LaneChangePlan plan = planner.Plan(req, {});
  REQUIRE(plan.accepted());
  const ComfortFigures c = PlanComfort(plan, 0.001);
  const double xf = plan.length_m;
  CHECK(xf == Approx(v * plan.duration_s).epsilon(1e-12));
  CHECK(c.duration_s == plan.duration_s);
  CHECK(c.peak_lat_acc_mps2 == Approx(6.0 * W * v * v / (xf * xf)).epsilon(kClosedForm));
  CHECK(c.peak_lat_jerk_mps3 == Approx(12.0 * W * v * v * v / (xf * xf * xf)).epsilon(kClosedForm));
  CHECK(c.rms_lat_jerk_mps3 == Approx(c.peak_lat_jerk_mps3).epsilon(kClosedForm));
  // RMS of a linear ramp sampled at 1 ms: (n+1)-point sum instead of the integral, < 1e-3.
  constexpr double kDiscreteRms = 1e-3;
  CHECK(c.rms_lat_acc_mps2 == Approx(c.peak_lat_acc_mps2 / std::sqrt(3.0)).epsilon(kDiscreteRms));
  // The planner's own dense check agrees on the peak.
  CHECK(plan.peak_lateral_accel_mps2 == Approx(c.peak_lat_acc_mps2).epsilon(1e-6));
}

TEST_CASE("a brisk synthetic human change against its re-plan: both sides have their known values", "[unit][analysis]") {
  // Human: quintic, W = 3.6 m in T = 4 s at 15 m/s: peak y_tt = 10 W / (sqrt 3 T^2) = 1.30 m/s^2.
  const Quintic q{10.0, 4.0, 3.6};
  const LateralTrack tr = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); });
  // Degree-5 fits over 1.7 s are exact on the quintic away from its ends (test_detection).
  LaneChangeDetectorOptions det;
  det.smoothing.order = 5;
  det.smoothing.half_window = 8;
  const DetectionResult d = DetectLaneChanges(tr, det);
  REQUIRE(d.changes.size() == 1);
  const HumanLaneChange& h = d.changes[0];
  constexpr double kSamplingOfPeak = 3e-3;  // y_tt sampled every 0.1 s near its flat peak
  CHECK(h.peak_lat_acc_mps2 == Approx(q.PeakAccel()).epsilon(kSamplingOfPeak));

  LaneChangeComparisonOptions opt;
  opt.closed_loop = false;  // the closed loop is the integration test's
  const PlannedComparison c = ComparePlanned(tr, h, opt);
  REQUIRE(c.planned);
  CHECK_FALSE(c.leader_constrained);
  CHECK(c.status == std::string("optimal"));
  CHECK(c.human.peak_lat_acc_mps2 == h.peak_lat_acc_mps2);
  // Planned: from the human's start state to the human's end offset. Its peak is the cubic's
  // closed form max(|y''(0)|, |y''(x_f)|) v^2 with the plan's own length and the start heading.
  const double v = h.start_speed_mps, W = h.end_y_m - h.start_y_m, xf = c.plan.distance_m;
  const auto k = CubicLaneChangeCoefficients(std::tan(h.start_heading_rad), xf, W);
  const double peak = std::max(std::abs(2.0 * k.a2), std::abs(2.0 * k.a2 + 6.0 * k.a3 * xf)) * v * v;
  CHECK(c.plan.peak_lat_acc_mps2 == Approx(peak).epsilon(kClosedForm));
  CHECK(c.plan.peak_lat_jerk_mps3 == Approx(std::abs(6.0 * k.a3) * v * v * v).epsilon(kClosedForm));
  // This human change is brisker than the planner's optimum (w_t = 1 trades about 5 s for
  // comfort, docs/planning.md): the plan is smoother and slower.
  CHECK(c.plan.duration_s > h.duration_s);
  CHECK(c.plan.peak_lat_acc_mps2 < c.human.peak_lat_acc_mps2);
  CHECK(c.plan.peak_lat_jerk_mps3 < c.human.peak_lat_jerk_mps3);
  // The overlay paths start at the local origin (front of the vehicle) and end at the offsets.
  REQUIRE_FALSE(c.planned_path.empty());
  CHECK(c.planned_path.front().x_m == Approx(0.0).margin(1e-9));
  CHECK(c.planned_path.back().y_m == Approx(h.end_y_m).margin(1e-6));
  CHECK(c.human_path.front().x_m == Approx(tr.x_m[h.start_index] - h.start_x_m).margin(1e-9));
}

TEST_CASE("a recorded leader is given to the planner and a gap too short is re-planned without it", "[unit][analysis]") {
  const Quintic q{10.0, 5.0, 3.6};
  LateralTrack tr = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); });
  LaneChangeComparisonOptions opt;
  opt.closed_loop = false;
  // Leader at 80 m, same speed: far beyond the Gipps distance; accepted with the leader.
  for (double& g : tr.gap_m) g = 80.0;
  DetectionResult d = DetectLaneChanges(tr);
  REQUIRE(d.changes.size() == 1);
  PlannedComparison c = ComparePlanned(tr, d.changes[0], opt);
  CHECK(c.leader_constrained);
  CHECK_FALSE(c.gap_rejected_with_leader);
  CHECK(c.planned);
  // Leader 6 m ahead (front to front: 1.5 m bumper gap) at the same speed: rejected, re-planned.
  for (double& g : tr.gap_m) g = 6.0;
  d = DetectLaneChanges(tr);
  REQUIRE(d.changes.size() == 1);
  c = ComparePlanned(tr, d.changes[0], opt);
  CHECK(c.leader_constrained);
  CHECK(c.gap_rejected_with_leader);
  CHECK(c.planned);
}

TEST_CASE("comparison options are validated, naming the field", "[unit][analysis]") {
  LaneChangeComparisonOptions o;
  o.tail_s = -1.0;
  try {
    o.Validate();
    FAIL("no throw");
  } catch (const InvalidParameter& e) {
    CHECK(std::string(e.what()).find("comparison.tail_s") != std::string::npos);
  }
}
