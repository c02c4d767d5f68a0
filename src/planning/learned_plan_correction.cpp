#include "safelane/planning/learned_plan_correction.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "safelane/core/error.hpp"

namespace safelane {

void LearnedPlanCorrectionOptions::Validate(const std::string& prefix) const {
  detail::RequirePositive(check_step_s, prefix + ".check_step_s");
  detail::RequirePositive(safe_distance_fraction, prefix + ".safe_distance_fraction");
  detail::RequirePositive(delay_step_s, prefix + ".delay_step_s");
  detail::RequireNonNegative(max_start_delay_s, prefix + ".max_start_delay_s");
}

const char* ToString(LearnedPlanOutcome o) {
  switch (o) {
    case LearnedPlanOutcome::kLearned: return "learned";
    case LearnedPlanOutcome::kLearnedDelayed: return "learned-delayed";
    case LearnedPlanOutcome::kCubicFallback: return "cubic-fallback";
    case LearnedPlanOutcome::kRejected: return "rejected";
  }
  return "rejected";
}

LearnedLaneChangeReference::LearnedLaneChangeReference(const LearnedLaneChangePlan& plan, const TrajectoryPoint& start,
                                                       double target_y_m, double start_delay_s)
    : plan_(plan), start_(start), target_y_m_(target_y_m), start_delay_s_(start_delay_s) {
  if (plan.lateral_fraction.empty() || plan.longitudinal_residual_m.size() != plan.lateral_fraction.size() ||
      !(plan.duration_s > 0.0) || !std::isfinite(plan.duration_s))
    throw InvalidParameter("learned plan", "needs a positive duration and as many longitudinal as lateral points");
  detail::RequireFinite(start.t_s, "learned_reference.start.t_s");
  detail::RequireFinite(start.x_m, "learned_reference.start.x_m");
  detail::RequireFinite(start.y_m, "learned_reference.start.y_m");
  detail::RequireNonNegative(start.speed_mps, "learned_reference.start.speed_mps");
  detail::RequireFinite(target_y_m, "learned_reference.target_y_m");
  detail::RequireNonNegative(start_delay_s, "learned_reference.start_delay_s");
}

ReferencePoint LearnedLaneChangeReference::Sample(double t_s) const {
  const double dt = t_s - start_.t_s, tau = dt - start_delay_s_, w = target_y_m_ - start_.y_m;
  // Before the start both profiles are 0 with zero derivatives: straight at v_0.
  const std::array<double, 4> f = tau > 0.0 ? plan_.LateralFractionDerivatives(tau) : std::array<double, 4>{};
  const std::array<double, 4> r = tau > 0.0 ? plan_.LongitudinalResidualDerivatives(tau) : std::array<double, 4>{};
  ReferencePoint p;
  p.t_s = t_s;
  p.x_m = start_.x_m + start_.speed_mps * dt + r[0];
  p.y_m = start_.y_m + w * f[0];
  const double xt = start_.speed_mps + r[1], yt = w * f[1], xtt = r[2], ytt = w * f[2];
  p.longitudinal_speed_mps = xt;
  p.heading_rad = std::atan2(yt, xt);
  p.speed_mps = std::hypot(xt, yt);
  // kappa = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2); 0 for a standing car.
  p.curvature_1pm = p.speed_mps > 1e-6 ? (xt * ytt - yt * xtt) / std::pow(p.speed_mps, 3) : 0.0;
  p.lateral_accel_mps2 = ytt;
  p.lateral_jerk_mps3 = w * f[3];
  return p;
}

LearnedPlanMargin CheckLearnedPlan(const LearnedLaneChangePlan& plan, const LaneChangeRequest& request, const Highway& road,
                                   const std::vector<VehicleTrack>& predicted, const SafeDistanceModel& model,
                                   double start_delay_s, const LearnedPlanCorrectionOptions& options) {
  options.Validate();
  if (request.target_lane < 1 || request.target_lane > road.lane_count())
    throw InvalidParameter("request.target_lane", "not a lane of the road");
  const TrajectoryPoint& e = request.ego;
  const VehicleGeometry& g = request.ego_geometry;
  const LearnedLaneChangeReference ref(plan, e, road.LaneCenterY(request.target_lane), start_delay_s);  // checks the plan
  const double end = start_delay_s + plan.duration_s;
  const int steps = static_cast<int>(std::ceil(end / options.check_step_s - 1e-9));
  // The roles of the cubic planner's check (planning/lane_change_problem.hpp), fixed at the
  // request: the source lane's nearest leader is checked as the ego's leader from now on (passing
  // it is a violation), the target lane's vehicles from the start of the change in their order
  // at each instant, whether or not the ego overlaps them laterally yet (otherwise a plan that
  // slides past a slow target-lane car in its own lane and cuts in ahead of it passes).
  const int source_lane = road.LaneAt(e.y_m);
  std::vector<char> target(predicted.size(), 0);
  std::size_t leader = predicted.size();
  double leader_x = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < predicted.size(); ++j) {
    const TrajectoryPoint p = predicted[j].trajectory.Sample(e.t_s);
    const int lane = road.LaneAt(p.y_m);
    target[j] = lane == request.target_lane;
    if (lane == source_lane && p.x_m > e.x_m && p.x_m < leader_x) {
      leader = j;
      leader_x = p.x_m;
    }
  }
  LearnedPlanMargin m;
  for (int i = 0; i <= steps; ++i) {
    const double dt = std::min(end, i * options.check_step_s);
    const ReferencePoint q = ref.Sample(e.t_s + dt);
    const double x = q.x_m, y = q.y_m;
    for (std::size_t j = 0; j < predicted.size(); ++j) {
      const VehicleTrack& o = predicted[j];
      const TrajectoryPoint p = o.trajectory.Sample(e.t_s + dt);
      const bool always = j == leader || (target[j] && dt >= start_delay_s);
      if (!always && std::abs(p.y_m - y) >= 0.5 * (g.width_m + o.geometry.width_m)) continue;
      const double dx = p.x_m - x;
      const bool ahead = j == leader || dx >= 0;
      const double d_safe = ahead ? model.Distance(e.speed_mps, std::max(0.0, p.speed_mps), g.length_m, o.geometry.length_m)
                                  : model.Distance(std::max(0.0, p.speed_mps), e.speed_mps, o.geometry.length_m, g.length_m);
      const double margin = (ahead ? dx : -dx) - options.safe_distance_fraction * d_safe;
      if (margin < m.margin_m) {
        m.margin_m = margin;
        m.critical_obstacle_id = o.id;
        m.critical_time_s = e.t_s + dt;
      }
    }
  }
  return m;
}

LearnedPlanCorrection CorrectLearnedPlan(const LearnedLaneChangePlan& plan, const LaneChangeRequest& request,
                                         const std::vector<VehicleTrack>& predicted, const LaneChangePlanner& cubic,
                                         const LearnedPlanCorrectionOptions& options) {
  options.Validate();
  LearnedPlanCorrection c;
  const SafeDistanceModel& model = cubic.safe_distance_model();
  c.undelayed = CheckLearnedPlan(plan, request, cubic.highway(), predicted, model, 0.0, options);
  c.delays_tried = 1;
  if (c.undelayed.margin_m >= 0.0) {
    c.outcome = LearnedPlanOutcome::kLearned;
    c.used = c.undelayed;
    return c;
  }
  for (int k = 1; k * options.delay_step_s <= options.max_start_delay_s + 1e-9; ++k) {
    const double delay = k * options.delay_step_s;
    const LearnedPlanMargin m = CheckLearnedPlan(plan, request, cubic.highway(), predicted, model, delay, options);
    ++c.delays_tried;
    if (m.margin_m >= 0.0) {
      c.outcome = LearnedPlanOutcome::kLearnedDelayed;
      c.start_delay_s = delay;
      c.used = m;
      return c;
    }
  }
  if (options.fallback_to_cubic) {
    c.cubic = cubic.Plan(request, predicted);
    c.outcome = c.cubic->accepted() ? LearnedPlanOutcome::kCubicFallback : LearnedPlanOutcome::kRejected;
  }
  return c;
}

}  // namespace safelane
