// Settings validation, the reference problem's and the default settings, the references.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "safelane/control/mpc.hpp"
#include "safelane/control/reference.hpp"
#include "safelane/core/error.hpp"

namespace safelane {

void MpcWeights::Validate(const std::string& prefix) const {
  detail::RequireNonNegative(lateral_offset, prefix + ".lateral_offset");
  detail::RequireNonNegative(heading, prefix + ".heading");
  detail::RequireNonNegative(speed, prefix + ".speed");
  detail::RequireNonNegative(steering, prefix + ".steering");
  detail::RequireNonNegative(accel, prefix + ".accel");
  detail::RequireNonNegative(steering_change, prefix + ".steering_change");
  detail::RequireNonNegative(accel_change, prefix + ".accel_change");
  detail::RequireNonNegative(first_accel_change_factor, prefix + ".first_accel_change_factor");
  detail::RequireNonNegative(terminal_factor, prefix + ".terminal_factor");
}

void MpcSafetyOptions::Validate(const std::string& prefix) const {
  gipps.Validate(prefix + ".gipps");
  detail::RequireNonNegative(lateral_margin_m, prefix + ".lateral_margin_m");
  detail::RequireNonNegative(gipps_floor_smoothing_m, prefix + ".gipps_floor_smoothing_m");
  if (lateral_exponent < 2 || lateral_exponent > 16 || lateral_exponent % 2 != 0)
    throw InvalidParameter(prefix + ".lateral_exponent", "must be an even integer in 2..16");
  detail::RequirePositive(ellipse_semi_axis_x_m, prefix + ".ellipse_semi_axis_x_m");
  detail::RequirePositive(ellipse_semi_axis_y_m, prefix + ".ellipse_semi_axis_y_m");
  detail::RequirePositive(l1_penalty, prefix + ".l1_penalty");
  detail::RequireNonNegative(quadratic_penalty, prefix + ".quadratic_penalty");
}

void MpcRealTimeOptions::Validate(const std::string& prefix) const {
  detail::RequireInRange(deadline_s, 1e-9, 10.0, prefix + ".deadline_s");
  detail::RequirePositive(max_violation, prefix + ".max_violation");
}

void IpoptSettings::Validate(const std::string& prefix) const {
  detail::RequirePositive(tol, prefix + ".tol");
  detail::RequirePositive(acceptable_tol, prefix + ".acceptable_tol");
  if (acceptable_iter < 0) throw InvalidParameter(prefix + ".acceptable_iter", "must be >= 0");
  detail::RequirePositive(acceptable_constr_viol_tol, prefix + ".acceptable_constr_viol_tol");
  if (max_iter < 0) throw InvalidParameter(prefix + ".max_iter", "must be >= 0");
  detail::RequirePositive(max_wall_time_s, prefix + ".max_wall_time_s");
  if (mu_strategy != "monotone" && mu_strategy != "adaptive")
    throw InvalidParameter(prefix + ".mu_strategy", "must be 'monotone' or 'adaptive'");
  detail::RequirePositive(mu_init, prefix + ".mu_init");
  if (mumps_mem_percent < 0) throw InvalidParameter(prefix + ".mumps_mem_percent", "must be >= 0");
  if (print_level < 0 || print_level > 12) throw InvalidParameter(prefix + ".print_level", "must be in [0, 12]");
  detail::RequirePositive(warm_start_bound_push, prefix + ".warm_start_bound_push");
  detail::RequirePositive(warm_start_bound_frac, prefix + ".warm_start_bound_frac");
  detail::RequirePositive(warm_start_mult_bound_push, prefix + ".warm_start_mult_bound_push");
  detail::RequirePositive(warm_start_slack_bound_push, prefix + ".warm_start_slack_bound_push");
  if (!(warm_start_slack_bound_frac > 0.0 && warm_start_slack_bound_frac <= 0.5))
    throw InvalidParameter(prefix + ".warm_start_slack_bound_frac", "must be in (0, 0.5] (Ipopt's range)");
  detail::RequirePositive(warm_start_mu_init, prefix + ".warm_start_mu_init");
  if (warm_start_max_iter < 1) throw InvalidParameter(prefix + ".warm_start_max_iter", "must be >= 1");
  if (!(warm_start_primal_above_violation > 0.0))
    throw InvalidParameter(prefix + ".warm_start_primal_above_violation", "must be > 0 (inf: always try the primal-dual start)");
  if (!(primal_mu_max >= mu_init))
    throw InvalidParameter(prefix + ".primal_mu_max", "must be >= mu_init (inf: Ipopt's own mu_max)");
  if (mumps_pivot_order < 0 || mumps_pivot_order > 7)
    throw InvalidParameter(prefix + ".mumps_pivot_order", "must be in [0, 7] (MUMPS ICNTL(7))");
  if (min_refinement_steps < 0) throw InvalidParameter(prefix + ".min_refinement_steps", "must be >= 0");
  detail::RequireNonNegative(constr_mult_init_max, prefix + ".constr_mult_init_max");
  real_time.Validate(prefix + ".real_time");
}
bool IpoptSettings::DependsOnWallClock() const {
  if (max_wall_time_s < kNoWallClockLimit_s || real_time.enabled) return true;
  for (const auto& [name, value] : numeric_options)
    if (name == "max_cpu_time" && value < kNoWallClockLimit_s) return true;
  for (const auto& [name, value] : integer_options)  // "--ipopt max_cpu_time=1" parses as an integer
    if (name == "max_cpu_time" && value < kNoWallClockLimit_s) return true;
  return false;
}

void IpoptSettings::UseIpoptDefaults() {
  mumps_pivot_order = 7;
  min_refinement_steps = 1;
  constr_mult_init_max = 1000.0;
}

void MpcSettings::Validate(const std::string& prefix) const {
  if (horizon_steps < 2 || horizon_steps > 1000) throw InvalidParameter(prefix + ".horizon_steps", "must be in [2, 1000]");
  detail::RequireInRange(step_s, 1e-3, 10.0, prefix + ".step_s");
  if (rk4_substeps < 1 || rk4_substeps > 100) throw InvalidParameter(prefix + ".rk4_substeps", "must be in [1, 100]");
  weights.Validate(prefix + ".weights");
  detail::RequireInRange(max_steering_rad, 1e-3, 1.5, prefix + ".max_steering_rad");
  if (!(max_steering_rate_radps > 0.0)) throw InvalidParameter(prefix + ".max_steering_rate_radps", "must be > 0 (inf = off)");
  if (!(max_accel_rate_mps3 > 0.0)) throw InvalidParameter(prefix + ".max_accel_rate_mps3", "must be > 0 (inf = off)");
  detail::RequireFinite(min_accel_mps2, prefix + ".min_accel_mps2");
  detail::RequireFinite(max_accel_mps2, prefix + ".max_accel_mps2");
  if (!(min_accel_mps2 < max_accel_mps2)) throw InvalidParameter(prefix + ".min_accel_mps2", "must be < max_accel_mps2");
  if (std::isnan(min_y_m) || std::isnan(max_y_m) || !(min_y_m < max_y_m))
    throw InvalidParameter(prefix + ".min_y_m", "must be < max_y_m");
  if (std::isnan(min_speed_mps) || min_speed_mps == kMpcInfinity)
    throw InvalidParameter(prefix + ".min_speed_mps", "must be a number or -inf (off)");
  if (!(max_lateral_accel_mps2 > 0.0)) throw InvalidParameter(prefix + ".max_lateral_accel_mps2", "must be > 0 (inf = off)");
  ego_geometry.Validate(prefix + ".ego_geometry");
  safety.Validate(prefix + ".safety");
  ipopt.Validate(prefix + ".ipopt");
  detail::RequireInRange(fallback_decel_mps2, 0.0, 15.0, prefix + ".fallback_decel_mps2");
  if (max_shifted_plan_fallbacks < 0) throw InvalidParameter(prefix + ".max_shifted_plan_fallbacks", "must be >= 0");
}

MpcSettings MpcSettings::ReferenceProblem() {
  MpcSettings s;  // the defaults are the reference problem's weights, N, dt, input bounds
  s.min_y_m = -1.875;
  s.max_y_m = 5.625;
  s.safety.kind = MpcSafetyOptions::Kind::kEllipse;
  s.safety.ellipse_semi_axis_x_m = 6.0;
  s.safety.ellipse_semi_axis_y_m = 2.2;
  s.safety.lateral_exponent = 2;
  s.safety.soft = false;
  s.ipopt.tol = 1e-6;
  return s;
}

MpcSettings MpcSettings::ReferenceClosedLoop() {
  MpcSettings s = ReferenceProblem();
  // The shifted primal-dual warm start with monotone mu from a small mu_init: fewer iterations
  // and less time than a larger mu_init or a primal warm start; adaptive mu needs fewer
  // iterations but more back-solves per iteration; monotone mu keeps the t0 solve at Ipopt's
  // own iteration count (measured: docs/mpc.md, "Solving, warm starts, fallbacks" and "Real-time tails").
  s.ipopt.warm_start_multipliers = true;
  s.ipopt.warm_start_mu_init = 1e-5;
  // The primal-dual attempt's budget: 15 iterations instead of 10. Where the keep-out
  // constraints are active the attempt at a small mu takes short steps (the
  // fraction-to-the-boundary rule near the active rows) and ran out of iterations just short of
  // converging, after which the primal retry started over from mu = 0.1; a much larger budget
  // lets the attempt wander instead (docs/mpc.md, "Real-time tails").
  s.ipopt.warm_start_max_iter = 15;
  // With that budget, pushes of 1e-4 off the bounds (variables, multipliers, the inequality
  // rows' slacks; IpoptSettings' default 1e-6, which the default problem keeps because it does
  // better with it) give the attempt room for longer steps; steps that took 1 iteration take 2
  // (docs/mpc.md, "Real-time tails").
  s.ipopt.warm_start_bound_push = 1e-4;
  s.ipopt.warm_start_bound_frac = 1e-4;
  s.ipopt.warm_start_mult_bound_push = 1e-4;
  s.ipopt.warm_start_slack_bound_push = 1e-4;
  s.ipopt.warm_start_slack_bound_frac = 1e-4;
  // Where the shifted plan breaks a keep-out ellipse that has just entered the horizon, the
  // primal-dual attempt backtracks through its whole budget before the primal retry; starting
  // primal there saves that. A threshold far above the shifted starts' usual violation (they are
  // otherwise feasible to round-off) skips no step where the attempt would have succeeded
  // (docs/mpc.md, "Real-time tails").
  s.ipopt.warm_start_primal_above_violation = 1e-2;
  return s;
}

MpcSettings MpcSettings::DynamicDefault(double road_min_y_m, double road_max_y_m) {
  MpcSettings s;
  const VehicleParameters v = VehicleParameters::Bmw320i();
  s.ego_geometry = v.geometry;
  s.rk4_substeps = 1;
  s.weights.terminal_factor = 1.0;
  s.max_steering_rad = 0.5;                             // far beyond highway use; the 1.066 rad lock is for parking
  s.max_steering_rate_radps = v.max_steering_rate_radps;  // 0.4 rad/s, CommonRoad vehicle 2
  s.min_accel_mps2 = -6.0;
  s.max_accel_mps2 = 2.0;
  s.min_y_m = road_min_y_m + 0.5 * v.geometry.width_m;
  s.max_y_m = road_max_y_m - 0.5 * v.geometry.width_m;
  s.max_lateral_accel_mps2 = 4.0;  // about 0.4 g, the comfort limit of METHODS.md sec. 4
  s.min_speed_mps = 0.0;           // no reversing (the MpcSettings field says why)
  s.safety.kind = MpcSafetyOptions::Kind::kGipps;
  s.safety.soft = true;
  s.ipopt.max_iter = 100;
  // On the default closed loop monotone mu fails the cold t0 solve within the iteration limit
  // and adaptive mu solves it; the primal-dual warm start halves the warm iterations (docs/mpc.md).
  s.ipopt.mu_strategy = "adaptive";
  s.ipopt.warm_start_multipliers = true;
  s.ipopt.max_wall_time_s = kControllerWallClockLimit_s;
  return s;
}

DynamicBicycleOptions MpcDynamicBicycleOptions() {
  DynamicBicycleOptions o;
  o.blend_speed_low_mps = 3.0;
  o.blend_speed_high_mps = 10.0;
  return o;
}

ConstantLaneReference::ConstantLaneReference(double lane_center_y_m, double speed_mps) {
  detail::RequireFinite(lane_center_y_m, "reference.lane_center_y_m");
  detail::RequireNonNegative(speed_mps, "reference.speed_mps");
  target_.y_m = lane_center_y_m;
  target_.heading_rad = 0.0;
  target_.speed_mps = speed_mps;
}

TabulatedReference::TabulatedReference(std::vector<TimedTarget> samples) : samples_(std::move(samples)) {
  if (samples_.empty()) throw std::invalid_argument("TabulatedReference: no samples");
  for (std::size_t i = 1; i < samples_.size(); ++i)
    if (!(samples_[i].t_s > samples_[i - 1].t_s))
      throw std::invalid_argument("TabulatedReference: times must increase (sample " + std::to_string(i) + ")");
}

MpcTarget TabulatedReference::Sample(double t_s) const {
  if (t_s <= samples_.front().t_s) return samples_.front().target;
  if (t_s >= samples_.back().t_s) return samples_.back().target;
  const auto it = std::upper_bound(samples_.begin(), samples_.end(), t_s,
                                   [](double t, const TimedTarget& s) { return t < s.t_s; });
  const TimedTarget& b = *it;
  const TimedTarget& a = *(it - 1);
  const double f = (t_s - a.t_s) / (b.t_s - a.t_s);
  MpcTarget r;
  r.y_m = a.target.y_m + f * (b.target.y_m - a.target.y_m);
  r.heading_rad = a.target.heading_rad + f * (b.target.heading_rad - a.target.heading_rad);
  r.speed_mps = a.target.speed_mps + f * (b.target.speed_mps - a.target.speed_mps);
  return r;
}

CubicLaneChangeReference::CubicLaneChangeReference(const LaneChangeReference& path, double speed_mps)
    : path_(path), speed_mps_(speed_mps) {
  detail::RequireNonNegative(speed_mps, "reference.speed_mps");
}

CubicLaneChangeReference::CubicLaneChangeReference(double t0_s, double y0_m, double y_final_m, double length_m,
                                                   double speed_mps, double initial_heading_rad)
    : path_(t0_s, 0.0, y0_m, speed_mps, 0.0, t0_s,
            CubicLaneChangePath(initial_heading_rad, length_m, y_final_m - y0_m)),
      speed_mps_(speed_mps) {
  detail::RequirePositive(speed_mps, "reference.speed_mps");
}

namespace {

MpcTarget PathTarget(const LaneChangeManoeuvre& m, double t_s, double speed_mps) {
  const ReferencePoint p = m.Sample(t_s);
  MpcTarget r;
  r.y_m = p.y_m;
  r.heading_rad = p.heading_rad;
  r.speed_mps = speed_mps;
  return r;
}

}  // namespace

MpcTarget CubicLaneChangeReference::Sample(double t_s) const { return PathTarget(path_, t_s, speed_mps_); }

ManoeuvreReference::ManoeuvreReference(const LaneChangeManoeuvre& manoeuvre, double speed_mps)
    : manoeuvre_(manoeuvre), speed_mps_(speed_mps) {
  detail::RequireNonNegative(speed_mps, "reference.speed_mps");
}

MpcTarget ManoeuvreReference::Sample(double t_s) const { return PathTarget(manoeuvre_, t_s, speed_mps_); }

}  // namespace safelane
