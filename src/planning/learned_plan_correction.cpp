#include "safelane/planning/learned_plan_correction.hpp"

#include <algorithm>
#include <cmath>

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

LearnedPlanMargin CheckLearnedPlan(const LearnedLaneChangePlan& plan, const LaneChangeRequest& request, const Highway& road,
                                   const std::vector<VehicleTrack>& predicted, const SafeDistanceModel& model,
                                   double start_delay_s, const LearnedPlanCorrectionOptions& options) {
  options.Validate();
  if (plan.lateral_fraction.empty() || plan.longitudinal_residual_m.size() != plan.lateral_fraction.size() ||
      !(plan.duration_s > 0.0))
    throw InvalidParameter("learned plan", "needs a positive duration and as many longitudinal as lateral points");
  if (request.target_lane < 1 || request.target_lane > road.lane_count())
    throw InvalidParameter("request.target_lane", "not a lane of the road");
  const TrajectoryPoint& e = request.ego;
  const VehicleGeometry& g = request.ego_geometry;
  const double y_target = road.LaneCenterY(request.target_lane);
  const double end = start_delay_s + plan.duration_s;
  const int steps = static_cast<int>(std::ceil(end / options.check_step_s - 1e-9));
  LearnedPlanMargin m;
  for (int i = 0; i <= steps; ++i) {
    const double dt = std::min(end, i * options.check_step_s), tau = dt - start_delay_s;
    const double x = e.x_m + e.speed_mps * dt + (tau > 0.0 ? plan.LongitudinalResidual(tau) : 0.0);
    const double y = e.y_m + (tau > 0.0 ? (y_target - e.y_m) * plan.LateralFraction(tau) : 0.0);
    for (const VehicleTrack& o : predicted) {
      const TrajectoryPoint p = o.trajectory.Sample(e.t_s + dt);
      if (std::abs(p.y_m - y) >= 0.5 * (g.width_m + o.geometry.width_m)) continue;
      const double dx = p.x_m - x;
      const double d_safe = dx >= 0 ? model.Distance(e.speed_mps, std::max(0.0, p.speed_mps), g.length_m, o.geometry.length_m)
                                    : model.Distance(std::max(0.0, p.speed_mps), e.speed_mps, o.geometry.length_m, g.length_m);
      const double margin = std::abs(dx) - options.safe_distance_fraction * d_safe;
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
