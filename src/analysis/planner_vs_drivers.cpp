#include "safelane/analysis/planner_vs_drivers.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "safelane/control/reference.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/highway.hpp"
#include "safelane/sim/mpc_controller.hpp"

namespace safelane {

LaneChangePlannerParameters LaneChangeComparisonOptions::DefaultComparisonPlanner() {
  LaneChangePlannerParameters p;
  p.max_start_delay_s = 0.0;  // the human chose the moment: start now or not at all
  return p;
}

LaneChangeComparisonOptions::LaneChangeComparisonOptions() : mpc(ClosedLoopMpcSettings()) {
  // 30 Ipopt iterations per solve instead of the closed loop's 100: warm solves need about 5,
  // the cold first one 13-18 (docs/mpc.md); a solve that needs more falls back as in the closed
  // loop, and a run over the whole subset stays within minutes (the limit is iterations, not
  // time, so the results do not depend on the machine's load).
  mpc.ipopt.max_iter = 30;
}

void LaneChangeComparisonOptions::Validate(const std::string& prefix) const {
  planner.Validate(prefix + ".planner");
  mpc.Validate(prefix + ".mpc");
  plant.Validate(prefix + ".plant");
  vehicle.Validate(prefix + ".vehicle");
  detail::RequireNonNegative(road_margin_m, prefix + ".road_margin_m");
  mpc_model.Validate(prefix + ".mpc_model");
  detail::RequireNonNegative(tail_s, prefix + ".tail_s");
  detail::RequirePositive(comfort_sample_step_s, prefix + ".comfort_sample_step_s");
  detail::RequirePositive(leader_length_m, prefix + ".leader_length_m");
  detail::RequirePositive(target_tolerance_m, prefix + ".target_tolerance_m");
  smoothing.Validate(prefix + ".smoothing");
}

ComfortFigures PlanComfort(const LaneChangePlan& plan, double step_s) {
  ComfortFigures c;
  if (!plan.reference) return c;
  const LaneChangeReference& ref = *plan.reference;
  c.duration_s = plan.duration_s;
  c.distance_m = plan.length_m;
  const double t0 = plan.start_time_s, t1 = plan.end_time_s;
  const int steps = std::max(1, static_cast<int>(std::ceil((t1 - t0) / step_s)));
  double sa = 0.0, sj = 0.0;
  for (int i = 0; i <= steps; ++i) {
    // Just inside the ends, so the samples are on the cubic (y_tt steps at both ends).
    const double f = std::clamp(static_cast<double>(i) / steps, 1e-9, 1.0 - 1e-9);
    const ReferencePoint p = ref.Sample(t0 + f * (t1 - t0));
    c.peak_lat_acc_mps2 = std::max(c.peak_lat_acc_mps2, std::abs(p.lateral_accel_mps2));
    c.peak_lat_jerk_mps3 = std::max(c.peak_lat_jerk_mps3, std::abs(p.lateral_jerk_mps3));
    sa += p.lateral_accel_mps2 * p.lateral_accel_mps2;
    sj += p.lateral_jerk_mps3 * p.lateral_jerk_mps3;
  }
  c.rms_lat_acc_mps2 = std::sqrt(sa / (steps + 1));
  c.rms_lat_jerk_mps3 = std::sqrt(sj / (steps + 1));
  return c;
}

namespace {

constexpr double kLeaderSampleStep_s = 0.1;  // samples of the leader's constant-speed track

ComfortFigures HumanFigures(const HumanLaneChange& h) {
  ComfortFigures c;
  c.duration_s = h.duration_s;
  c.distance_m = h.distance_m;
  c.peak_lat_acc_mps2 = h.peak_lat_acc_mps2;
  c.rms_lat_acc_mps2 = h.rms_lat_acc_mps2;
  c.peak_lat_jerk_mps3 = h.peak_lat_jerk_mps3;
  c.rms_lat_jerk_mps3 = h.rms_lat_jerk_mps3;
  return c;
}

// The plan with the recorded leader (at constant speed) when there is one; without it when that
// gap is rejected. `obstacles` keeps what the accepted plan was made against.
LaneChangePlan PlanAgainstLeader(const ComparisonScene& scene, const LaneChangeComparisonOptions& options,
                                 std::vector<VehicleTrack>& obstacles, PlannedComparison& out) {
  obstacles = scene.leader;
  out.leader_constrained = !obstacles.empty();
  const LaneChangePlanner planner(options.planner, DefaultSafeDistanceModel(), scene.road);
  LaneChangePlan plan = planner.Plan(scene.request, obstacles);
  if (!plan.accepted() && out.leader_constrained) {
    out.gap_rejected_with_leader = plan.status == LaneChangePlanStatus::kGapRejected;
    obstacles.clear();
    plan = planner.Plan(scene.request, obstacles);
  }
  return plan;
}

// The MPC on the CVODE plant tracking the plan from the human's start state: path and time
// errors, peak lateral acceleration, solver faults, and whether the target lane was reached.
void TrackInClosedLoop(const ComparisonScene& scene, const LaneChangePlan& plan, const std::vector<VehicleTrack>& obstacles,
                       const HumanLaneChange& h, double half_len, const LaneChangeComparisonOptions& options,
                       PlannedComparison& out) {
  const LaneChangeRequest& req = scene.request;
  MpcSettings s = options.mpc;
  s.ego_geometry = options.vehicle.geometry;
  s.min_y_m = scene.road.RightEdgeY() - options.road_margin_m + 0.5 * options.vehicle.geometry.width_m;
  s.max_y_m = scene.road.LeftEdgeY() + options.road_margin_m - 0.5 * options.vehicle.geometry.width_m;
  NonlinearMpc mpc(DynamicBicycle(options.vehicle, options.mpc_model), s);
  VehicleState x0;
  x0.x_m = req.ego.x_m;
  x0.y_m = req.ego.y_m;
  x0.heading_rad = req.ego.heading_rad;
  x0.vx_mps = req.ego.speed_mps;
  EgoPlant plant(options.vehicle, x0, options.plant);
  const LaneChangeReference& ref = *plan.reference;
  const CubicLaneChangeReference mpc_ref(ref, req.ego.speed_mps);
  const CubicLaneChangePath& path = ref.path();
  const double xs = ref.path_start_x_m(), ys = ref.path_start_y_m();
  const double period = options.plant.period_s;
  const int steps = static_cast<int>(std::ceil((plan.end_time_s + options.tail_s) / period));
  double se = 0.0, sh = 0.0, s_time = 0.0, solve_s = 0.0;
  double last_ydot = std::numeric_limits<double>::quiet_NaN();
  auto record = [&](const VehicleState& st) {
    const double e_y = st.y_m - (ys + path.Y(st.x_m - xs));
    double e_psi = st.heading_rad - path.Heading(st.x_m - xs);
    e_psi = std::atan2(std::sin(e_psi), std::cos(e_psi));
    se += e_y * e_y;
    const double e_t = st.y_m - ref.Sample(plant.time_s()).y_m;
    s_time += e_t * e_t;
    sh += e_psi * e_psi;
    out.tracking.lateral_max_m = std::max(out.tracking.lateral_max_m, std::abs(e_y));
    out.tracking.heading_max_rad = std::max(out.tracking.heading_max_rad, std::abs(e_psi));
    ++out.tracking.steps;
    out.simulated_path.push_back({plant.time_s(), st.x_m + half_len, st.y_m});
    const double ydot = st.vx_mps * std::sin(st.heading_rad) + st.vy_mps * std::cos(st.heading_rad);
    if (std::isfinite(last_ydot))
      out.tracking.peak_lat_acc_mps2 = std::max(out.tracking.peak_lat_acc_mps2, std::abs(ydot - last_ydot) / period);
    last_ydot = ydot;
  };
  record(plant.state());
  for (int k = 0; k < steps; ++k) {
    const MpcSolution sol = mpc.Solve(plant.time_s(), mpc.StateVector(plant.state()), plant.last_input(), mpc_ref, obstacles);
    solve_s += sol.stats.wall_time_s;
    if (!IsSolved(sol.stats.status)) {
      if (out.tracking.mpc_not_solved++ == 0)
        out.tracking.first_failure = std::string(ToString(sol.stats.status)) + " at t = " + std::to_string(plant.time_s()) +
                                     " s: " + sol.stats.message;
    }
    if (sol.stats.fallback != MpcFallback::kNone) ++out.tracking.mpc_fallbacks;
    const PlantStepResult r = plant.Step(sol.first_input);
    if (!r.ok) {
      out.tracking.plant_ok = false;
      break;
    }
    record(plant.state());
  }
  out.tracked = out.tracking.plant_ok;
  const double n = std::max(1, out.tracking.steps);
  out.tracking.lateral_rms_m = std::sqrt(se / n);
  out.tracking.heading_rms_rad = std::sqrt(sh / n);
  out.tracking.lateral_time_rms_m = std::sqrt(s_time / n);
  out.tracking.final_lateral_error_m = std::abs(plant.state().y_m - h.end_y_m);
  out.tracking.reached_target = out.tracking.plant_ok &&
                                out.tracking.final_lateral_error_m < options.target_tolerance_m &&
                                plant.state().x_m >= ref.path_start_x_m() + path.length_m();
  out.tracking.mean_solve_ms = 1e3 * solve_s / std::max(1, steps);
}

// The simulated change measured like the human one (Savitzky-Golay derivatives over the plan's
// window), when it was tracked and long enough for the filter.
void MeasureTrackedComfort(const LaneChangePlan& plan, const LaneChangeComparisonOptions& options, PlannedComparison& out) {
  std::vector<double> ysim;
  for (const ComparisonSample& p : out.simulated_path) ysim.push_back(p.y_m);
  if (!out.tracked || ysim.size() < static_cast<std::size_t>(2 * options.smoothing.half_window + 1)) return;
  const double period = options.plant.period_s;
  const std::vector<double> ay = SavitzkyGolay(ysim, period, 2, options.smoothing);
  const std::vector<double> jy = options.smoothing.order >= 3 ? SavitzkyGolay(ysim, period, 3, options.smoothing)
                                                              : std::vector<double>(ysim.size(), 0.0);
  ComfortFigures& c = out.tracked_comfort;
  c.duration_s = out.plan.duration_s;
  c.distance_m = out.plan.distance_m;
  double sa = 0.0, sj = 0.0;
  int cnt = 0;
  for (std::size_t i = 0; i < ysim.size(); ++i) {
    const double t = out.simulated_path[i].t_s;
    if (t < plan.start_time_s - 1e-9 || t > plan.end_time_s + 1e-9) continue;
    c.peak_lat_acc_mps2 = std::max(c.peak_lat_acc_mps2, std::abs(ay[i]));
    c.peak_lat_jerk_mps3 = std::max(c.peak_lat_jerk_mps3, std::abs(jy[i]));
    sa += ay[i] * ay[i];
    sj += jy[i] * jy[i];
    ++cnt;
  }
  c.rms_lat_acc_mps2 = std::sqrt(sa / std::max(1, cnt));
  c.rms_lat_jerk_mps3 = std::sqrt(sj / std::max(1, cnt));
}

}  // namespace

// The human's change as a two-lane road (lane width = its lateral offset) and the request of a
// planned change from the human's start: local x from the human's start (vehicle centre = front
// centre - L/2), y as recorded; the recorded leader at constant speed.
ComparisonScene SceneOfChange(const LateralTrack& track, const HumanLaneChange& h, const LaneChangeComparisonOptions& options) {
  const double offset = h.end_y_m - h.start_y_m;
  HighwayParameters hp;
  hp.lane_count = 2;
  hp.lane_width_m = std::abs(offset);
  hp.first_lane_center_y_m = offset > 0 ? h.start_y_m : h.end_y_m;
  hp.reference_y_m = hp.first_lane_center_y_m;
  LaneChangeRequest req;
  req.ego.t_s = 0.0;
  req.ego.x_m = -0.5 * track.geometry.length_m;  // centre; the front is at the local origin
  req.ego.y_m = h.start_y_m;
  req.ego.heading_rad = std::clamp(h.start_heading_rad, -1.0, 1.0);
  req.ego.speed_mps = h.start_speed_mps;
  req.ego_geometry = options.vehicle.geometry;
  req.source_lane = offset > 0 ? 1 : 2;
  req.target_lane = offset > 0 ? 2 : 1;
  req.planned_accel_mps2 = 0.0;
  ComparisonScene scene{Highway(hp), req, {}};
  if (std::isfinite(h.leader_gap_m) && std::isfinite(h.leader_speed_mps)) {
    const double horizon = options.planner.max_start_delay_s + options.planner.max_duration_s + options.tail_s + 5.0;
    VehicleGeometry lg;
    lg.length_m = options.leader_length_m;
    // Leader's centre: ego front + front-to-front gap - half the leader's length.
    scene.leader.push_back(ConstantSpeedTrack(1, h.leader_gap_m - 0.5 * lg.length_m, h.start_y_m,
                                              std::max(0.0, h.leader_speed_mps), lg, horizon, kLeaderSampleStep_s));
  }
  return scene;
}

// Phases: the human's figures and path, the scene in local coordinates, the plan (against the
// recorded leader when it allows one), its comfort and path, then optionally the closed loop.
PlannedComparison ComparePlanned(const LateralTrack& track, const HumanLaneChange& h, const LaneChangeComparisonOptions& options) {
  options.Validate();
  PlannedComparison out;
  out.human = HumanFigures(h);
  const double half_len = 0.5 * track.geometry.length_m;
  for (std::size_t i = h.start_index; i <= h.end_index && i < track.size(); ++i)
    out.human_path.push_back({track.dt_s * static_cast<double>(i - h.start_index), track.x_m[i] - h.start_x_m, track.y_m[i]});

  const ComparisonScene scene = SceneOfChange(track, h, options);
  std::vector<VehicleTrack> obstacles;
  const LaneChangePlan plan = PlanAgainstLeader(scene, options, obstacles, out);
  out.status = ToString(plan.status);
  out.message = plan.message;
  if (!plan.accepted()) return out;
  out.planned = true;
  out.plan = PlanComfort(plan, options.comfort_sample_step_s);
  for (int k = 0;; ++k) {
    const double t = std::min(plan.start_time_s + 0.1 * k, plan.end_time_s);
    const ReferencePoint p = plan.reference->Sample(t);
    out.planned_path.push_back({t, p.x_m + half_len, p.y_m});
    if (t >= plan.end_time_s) break;
  }
  if (!options.closed_loop) return out;
  TrackInClosedLoop(scene, plan, obstacles, h, half_len, options, out);
  MeasureTrackedComfort(plan, options, out);
  return out;
}
}  // namespace safelane
