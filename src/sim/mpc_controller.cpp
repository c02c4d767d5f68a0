#include "safelane/sim/mpc_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "safelane/core/error.hpp"
#include "safelane/prediction/predictors.hpp"
#include "safelane/safety/risk.hpp"
#include "safelane/safety/safe_distance_model.hpp"

namespace safelane {

namespace {

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

/// The planned ego motion as a trajectory (for the risk the planner expects).
Trajectory PlanTrajectory(const MpcSolution& sol) {
  Trajectory plan;
  for (int k = 0; k < sol.times_s.size(); ++k) {
    TrajectoryPoint p;
    p.t_s = sol.times_s(k);
    p.x_m = sol.states(k, DynamicBicycle::kX);
    p.y_m = sol.states(k, DynamicBicycle::kY);
    p.heading_rad = sol.states(k, DynamicBicycle::kPsi);
    p.speed_mps = std::hypot(sol.states(k, DynamicBicycle::kVx), sol.states(k, DynamicBicycle::kVy));
    if (k < sol.inputs.rows()) p.accel_mps2 = sol.inputs(k, 1);
    if (!std::isfinite(p.x_m + p.y_m + p.heading_rad + p.speed_mps + p.accel_mps2)) break;
    plan.Append(p);
  }
  return plan;
}

}  // namespace

MpcSettings ClosedLoopMpcSettings() {
  MpcSettings s = MpcSettings::DynamicDefault(-5.625, 5.625);  // road bounds are reset from the scenario
  s.ipopt.max_wall_time_s = kNoWallClockLimit_s;
  // The primal-dual warm start gets the whole iteration budget: in the closed loop each new
  // forecast moves the obstacles enough that it often needs more than the default budget, and
  // the primal retry then starts over; fewer iterations and fallback steps in all (figures:
  // docs/mpc.md, "Solving, warm starts, fallbacks").
  s.ipopt.warm_start_max_iter = s.ipopt.max_iter;
  // A controller re-solves every 0.1 s from a new state: a tol of 1e-4 (DynamicDefault: 1e-6,
  // which the benchmark problems keep) saves iterations without adding a collision or a
  // fallback step (docs/closed-loop.md, "Monte-Carlo results").
  s.ipopt.tol = 1e-4;
  // Stop at the first "acceptable" iterate: optimality to 1e-3 (Ipopt's scaled error) and
  // complementarity to Ipopt's 1e-2, but the constraints (the plan's own dynamics, the bounds,
  // the keep-out rows with their slacks) to the same 1e-4 as a converged solve, so the plan is
  // as feasible as before and only slightly less optimal. A real-time controller gains more
  // from the iterations saved than it loses to the last digits of the optimum: the hardest
  // braking steps end at an acceptable point instead of the iteration limit, and the risk
  // figures are unchanged (docs/mpc.md, "Solving, warm starts, fallbacks").
  s.ipopt.acceptable_iter = 1;
  s.ipopt.acceptable_tol = 1e-3;
  s.ipopt.acceptable_constr_viol_tol = 1e-4;
  // The speed along the road in the cost (MpcWeights::speed_along_road): with the body speed a
  // car braking behind a truck in its lane wove across the lane to keep v_x up while covering
  // less road. Not in DynamicDefault: on the benchmark's lane change at 25 m/s it costs the cold
  // and warm solves' tails (docs/mpc.md) and changes nothing that matters there.
  s.weights.speed_along_road = true;
  // Ipopt's warm-start pushes off the bounds: 1e-9 instead of 1e-6. With 1e-6 the pushed slacks
  // and multipliers alone put the start above tol, so even an unchanged situation cost one
  // Ipopt iteration; with 1e-9 such steps end at iteration 0 (docs/closed-loop.md, "Speed"). They were held back while the MPC could swerve past a stopped truck on its own
  // (emergency-braking episode 181 of LSTM-MPC collided half beside it); confined to its lanes
  // (MpcControllerOptions::confine_to_lanes) it cannot.
  s.ipopt.warm_start_bound_push = 1e-9;
  s.ipopt.warm_start_bound_frac = 1e-9;
  s.ipopt.warm_start_mult_bound_push = 1e-9;
  // The inequality slacks' pushes stay at 1e-2, the value Ipopt 3.11 takes when they are not
  // given (its slack_bound_push): here, where forecasts refresh and active sets move from step
  // to step, a tight push costs iterations (eight base runs: 1548 Ipopt iterations at 1e-2,
  // 1556 at 3e-3, 1667 at 1e-4, 1689 at 1e-6, 1693 at 1e-9; measured 2026-12-18), unlike on
  // the NMPC benchmark's fixed obstacles (IpoptSettings::warm_start_slack_bound_push).
  s.ipopt.warm_start_slack_bound_push = 1e-2;
  s.ipopt.warm_start_slack_bound_frac = 1e-2;
  return s;
}

void MpcControllerOptions::Validate(const std::string& prefix) const {
  mpc.Validate(prefix + ".mpc");
  mpc_model.Validate(prefix + ".mpc_model");
  planner.Validate(prefix + ".planner");
  detail::RequirePositive(replan_period_s, prefix + ".replan_period_s");
  detail::RequirePositive(obstacle_range_m, prefix + ".obstacle_range_m");
  detail::RequireInRange(abort_safe_distance_fraction, 0.0, 1.0, prefix + ".abort_safe_distance_fraction");
  detail::RequirePositive(abort_check_step_s, prefix + ".abort_check_step_s");
  detail::RequirePositive(max_plausible_speed_mps, prefix + ".max_plausible_speed_mps");
  detail::RequirePositive(max_plausible_reversal_m, prefix + ".max_plausible_reversal_m");
  detail::RequireInRange(lane_overhang_m, 0.0, 2.0, prefix + ".lane_overhang_m");
  detail::RequirePositive(follow_gap_closing_time_s, prefix + ".follow_gap_closing_time_s");
  detail::RequireInRange(follow_time_margin_s, 0.0, 5.0, prefix + ".follow_time_margin_s");
}

double FollowingSpeed(double t_s, const VehicleState& ego, const VehicleGeometry& ego_geometry, double desired_speed_mps,
                      const std::vector<VehicleTrack>& predicted, const Highway& road, int lane_lo, int lane_hi,
                      const SafeDistanceModel& model, double closing_time_s, double time_margin_s) {
  const double v = ego.speed_mps();
  double v_ref = desired_speed_mps;
  for (const VehicleTrack& o : predicted) {
    const TrajectoryPoint p = o.trajectory.Sample(t_s);
    const int lane = road.LaneAt(p.y_m);
    if (p.x_m <= ego.x_m || lane < lane_lo || lane > lane_hi) continue;
    const double surplus_m = (p.x_m - ego.x_m) - model.Distance(v, p.speed_mps, ego_geometry.length_m, o.geometry.length_m) -
                             time_margin_s * v;
    v_ref = std::min(v_ref, p.speed_mps + surplus_m / closing_time_s);
  }
  return std::max(v_ref, 0.0);
}

MpcController::MpcController(std::shared_ptr<const Predictor> predictor, const MpcControllerOptions& options)
    : predictor_(std::move(predictor)), options_(options) {
  if (!predictor_) throw InvalidParameter("mpc_controller.predictor", "must not be null");
  predictor_name_ = predictor_->name();
  options_.Validate();
}

MpcController::MpcController(PredictorFactory factory, std::string predictor_name, const MpcControllerOptions& options)
    : factory_(std::move(factory)), predictor_name_(std::move(predictor_name)), options_(options) {
  if (!factory_) throw InvalidParameter("mpc_controller.predictor", "factory must be callable");
  options_.Validate();
}

MpcController::~MpcController() = default;

std::string MpcController::name() const { return predictor_name_ + "-mpc"; }

void MpcController::Reset() {
  if (mpc_) mpc_->Reset();
  if (factory_) predictor_.reset();  // the next episode's world may differ
  manoeuvre_.reset();
  committed_ = false;
  plan_shortfall_m_ = 0.0;
  lane_ = 0;
  next_plan_s_ = 0.0;
  changes_started_ = 0;
  aborts_ = 0;
  log_.clear();
}

std::vector<VehicleTrack> MpcController::Predict(const EgoObservation& obs, const std::vector<double>& times,
                                                 MpcStepLog& log) const {
  PredictionScene near;
  near.time_s = obs.scene->time_s;
  near.highway = obs.scene->highway;
  for (const AgentHistory& a : obs.scene->agents)
    if (!a.samples.empty() && std::abs(a.present().state.x_m - obs.ego.x_m) <= options_.obstacle_range_m)
      near.agents.push_back(a);
  if (near.agents.empty()) return {};
  // A predictor's output is checked before the MPC sees it: a non-finite or absurd forecast
  // would make every solve fail (or plan against a phantom); the vehicle's constant-velocity
  // forecast from its observed present replaces it, and the step log counts it. A predictor
  // that fails outright (a network producing NaN cannot build its Trajectory, which rejects
  // non-finite points, and throws) is replaced for every vehicle of the step.
  const ConstantVelocityPredictor cv;
  std::vector<VehicleTrack> out;
  try {
    out = predictor_->PredictAll(near, times);
  } catch (const std::exception& e) {
    log.prediction_faults = static_cast<int>(near.agents.size());
    log.prediction_fault = std::string("predictor failed: ") + e.what();
    return cv.PredictAll(near, times);
  }
  if (out.size() != near.agents.size()) {
    log.prediction_faults = static_cast<int>(near.agents.size());
    log.prediction_fault = "predictor returned " + std::to_string(out.size()) + " tracks for " +
                           std::to_string(near.agents.size()) + " vehicles";
    out = cv.PredictAll(near, times);
    return out;
  }
  for (std::size_t i = 0; i < out.size(); ++i) {
    const TrajectoryPoint& p0 = near.agents[i].present().state;
    const std::vector<TrajectoryPoint>& pts = out[i].trajectory.points();
    std::string why;
    double farthest_x_m = p0.x_m;  // max_plausible_reversal_m
    if (pts.size() != times.size()) why = "has " + std::to_string(pts.size()) + " points, expected " + std::to_string(times.size());
    for (std::size_t k = 0; why.empty() && k < pts.size(); ++k) {
      const TrajectoryPoint& p = pts[k];
      const double lead = times[k] - p0.t_s;
      if (!std::isfinite(p.t_s + p.x_m + p.y_m + p.heading_rad + p.speed_mps + p.accel_mps2))
        why = "non-finite value at t = " + std::to_string(times[k]) + " s";
      else if (std::abs(p.t_s - times[k]) > 1e-6)
        why = "point " + std::to_string(k) + " at t = " + std::to_string(p.t_s) + " s, expected " + std::to_string(times[k]);
      else if (std::hypot(p.x_m - p0.x_m, p.y_m - p0.y_m) > options_.max_plausible_speed_mps * lead + 5.0 ||
               std::abs(p.speed_mps) > options_.max_plausible_speed_mps)
        why = "implausible motion at t = " + std::to_string(times[k]) + " s";
      else if ((farthest_x_m = std::max(farthest_x_m, p.x_m)) - p.x_m > options_.max_plausible_reversal_m)
        why = "goes back along the road at t = " + std::to_string(times[k]) + " s";
    }
    if (why.empty()) continue;
    if (log.prediction_faults++ == 0) log.prediction_fault = "vehicle " + std::to_string(near.agents[i].id) + ": " + why;
    out[i] = cv.Predict(near, i, times);
  }
  return out;
}

void MpcController::Decide(const EgoObservation& obs, const std::vector<VehicleTrack>& predicted, MpcStepLog& log) {
  const Highway& road = obs.scene->highway;
  const double t = obs.time_s;
  const int occupied = road.NearestLane(obs.ego.y_m);

  auto plan_now = [&](int source, int target) {
    LaneChangeRequest request;
    request.ego = {t, obs.ego.x_m, obs.ego.y_m, obs.ego.heading_rad, obs.ego.speed_mps(), obs.last_input.accel_mps2};
    request.ego_geometry = obs.vehicle->geometry;
    request.source_lane = source;
    request.target_lane = target;
    const auto t_start = std::chrono::steady_clock::now();
    LaneChangePlan plan = planner_->Plan(request, predicted);
    log.planner_ms += 1e3 * Seconds(t_start, std::chrono::steady_clock::now());
    return plan;
  };

  if (manoeuvre_) {
    const auto abort_change = [&](const char* rule) {
      manoeuvre_.reset();
      committed_ = false;
      ++aborts_;
      log.decision = "aborted";
      log.decision_rule = rule;
      next_plan_s_ = t + 4.0 * options_.replan_period_s;  // let the situation settle before retrying
    };
    if (options_.commit_after_crossing && !committed_ &&
        (road.LaneAt(obs.ego.y_m) == manoeuvre_target_lane_ || road.LaneAt(LateralStopY(obs)) == manoeuvre_target_lane_)) {
      // The point of no return (MpcControllerOptions::commit_after_crossing): the centre is
      // across the marking, or will be before the car can stop its lateral motion.
      committed_ = true;
      log.decision_rule = "committed";
    }
    if (!committed_ && plan_shortfall_m_ > 0.5 * road.lane_width_m()) {
      // The MPC turned back: its last plan ends more than half a lane short of the path, toward
      // the source lane (its keep-out constraints, with the full Gipps distance, would not let
      // it in). Completing the change now would hand it a target lane it is leaving.
      abort_change("abort-mpc-turned-back");
    } else if (t >= manoeuvre_->lane_change_end_time_s() && occupied == manoeuvre_target_lane_ &&
               (!options_.confine_to_lanes || InLaneCorridor(road, obs, manoeuvre_target_lane_))) {
      // The path has ended and the ego is in the target lane: keep that lane from now on.
      lane_ = manoeuvre_target_lane_;
      manoeuvre_.reset();
      committed_ = false;
      log.decision = "keep-lane";
      log.decision_rule = "completed";
    } else if (!committed_ &&
               (occupied == manoeuvre_source_lane_ ||
                (options_.confine_to_lanes && !InLaneCorridor(road, obs, manoeuvre_target_lane_))) &&
               RemainingMargin(obs, predicted) < 0.0) {
      // Not yet across and the gap is closing on the new predictions: give the change up.
      abort_change("abort-gap-closing");
    } else {
      log.decision = "changing";
    }
  }
  if (!manoeuvre_ && log.decision.empty() && occupied != lane_ && !options_.confine_to_lanes) {
    // Not changing lanes, yet the ego is nearer another lane's centre (the MPC moved it there to
    // keep clear of a vehicle): that is the lane it is in now; a lane change out of it is
    // planned like any other rather than forced back along the old reference. (Confined to its
    // lanes the MPC cannot do that: a car across a marking is returning from an aborted change.)
    lane_ = occupied;
  }
  if (!manoeuvre_ && log.decision.empty()) {
    const int wanted = obs.target_lane;
    if (wanted != lane_ && t >= next_plan_s_) {
      next_plan_s_ = t + options_.replan_period_s;
      const int next_lane = lane_ + (wanted > lane_ ? 1 : -1);  // one lane at a time
      const LaneChangePlan plan = plan_now(lane_, next_lane);
      if (plan.accepted() && plan.reference && plan.start_delay_s <= 0.5 * obs.period_s) {
        manoeuvre_.emplace(*plan.reference);
        plan_shortfall_m_ = 0.0;
        manoeuvre_source_lane_ = lane_;
        manoeuvre_target_lane_ = next_lane;
        committed_ = false;
        ++changes_started_;
        log.decision = "changing";
        log.decision_rule = "started";
      } else {
        log.decision = "waiting-for-gap";
      }
    } else {
      log.decision = wanted != lane_ ? "waiting-for-gap" : "keep-lane";
    }
  }
  log.reference_lane = manoeuvre_ ? manoeuvre_target_lane_ : lane_;
}

double MpcController::RemainingMargin(const EgoObservation& obs, const std::vector<VehicleTrack>& predicted) const {
  const SafeDistanceModel& model = planner_->safe_distance_model();
  const VehicleGeometry& ego = obs.vehicle->geometry;
  const double speed = obs.ego.speed_mps();
  double worst = std::numeric_limits<double>::infinity();
  // From now to the end of the path (at least now: the path may have ended before the ego arrived).
  const double end = std::max(obs.time_s, manoeuvre_->lane_change_end_time_s());
  for (double t = obs.time_s; t <= end; t += options_.abort_check_step_s) {
    const ReferencePoint r = manoeuvre_->Sample(t);
    for (const VehicleTrack& o : predicted) {
      const TrajectoryPoint p = o.trajectory.Sample(t);
      if (std::abs(p.y_m - r.y_m) >= 0.5 * (ego.width_m + o.geometry.width_m)) continue;
      const double dx = p.x_m - r.x_m;
      const double d_safe = dx >= 0 ? model.Distance(speed, p.speed_mps, ego.length_m, o.geometry.length_m)
                                    : model.Distance(p.speed_mps, speed, o.geometry.length_m, ego.length_m);
      worst = std::min(worst, std::abs(dx) - options_.abort_safe_distance_fraction * d_safe);
    }
  }
  return worst;
}

// Confinement (options_.confine_to_lanes). The car's allowed outer edge is the lane marking plus
// the overhang; its centre then stays `reach` inside the lane's edges.
double MpcController::LaneReach(double ego_width_m) const { return 0.5 * ego_width_m - options_.lane_overhang_m; }

bool MpcController::InLaneCorridor(const Highway& road, const EgoObservation& obs, int lane) const {
  const double half_free = std::max(0.5 * road.lane_width_m() - LaneReach(obs.vehicle->geometry.width_m), 0.0);
  // A change completes only once the car is inside the bounds it will then keep and can stop
  // its lateral motion there: otherwise the first solves of the new lane start outside them, or
  // moving out faster than they allow, and are infeasible (both happened). Room to stop:
  // y'^2 / (2 a_y,max) plus 0.2 s at y' for the steering to turn (0.4 rad/s rate limit).
  const double offset = obs.ego.y_m - road.LaneCenterY(lane);
  const double stop_m = LateralStopY(obs) - obs.ego.y_m;  // signed
  const double toward_edge = stop_m * offset >= 0.0 ? std::abs(stop_m) : 0.0;  // moving away from the centre
  return std::abs(offset) + toward_edge <= half_free;
}

std::pair<int, int> MpcController::DecisionLanes() const {
  // lane_ stays the source lane until a change completes; a committed change has left it.
  if (manoeuvre_ && committed_) return {manoeuvre_target_lane_, manoeuvre_target_lane_};
  const int target = manoeuvre_ ? manoeuvre_target_lane_ : lane_;
  return {std::min(lane_, target), std::max(lane_, target)};
}

double MpcController::LateralStopY(const EgoObservation& obs) const {
  const VehicleState& e = obs.ego;
  const double y_rate = e.vx_mps * std::sin(e.heading_rad) + e.vy_mps * std::cos(e.heading_rad);
  const double a_lat = options_.mpc.max_lateral_accel_mps2;
  const double stop_m = (std::isfinite(a_lat) ? y_rate * y_rate / (2.0 * a_lat) : 0.0) + 0.2 * std::abs(y_rate);
  return e.y_m + std::copysign(stop_m, y_rate);
}

void MpcController::ConfineToLanes(const Highway& road, const EgoObservation& obs) {
  // The lanes the decision layer gives the car (the kept lane; source and target during a
  // change) and those its body is already in beyond the overhang and a tolerance for the
  // plant's deviation from the plan: a car across a marking (after an aborted change, or a
  // change the MPC held back from) may go either way, but a car in its lane cannot swerve into
  // the next one on the MPC's own initiative. "Already in" counts the body from where it is to
  // where it can stop its lateral motion: a change aborted while the car moves toward the
  // target lane at 1 m/s otherwise confined it to the source lane, whose bound it could no
  // longer keep (an infeasible solve and a fallback step in 9 of 200 lane-change episodes).
  const double ego_width_m = obs.vehicle->geometry.width_m;
  const double y_stop = LateralStopY(obs);
  const double y_lo = std::min(obs.ego.y_m, y_stop), y_hi = std::max(obs.ego.y_m, y_stop);
  const double reach = LaneReach(ego_width_m);
  const double inset = options_.lane_overhang_m + kLaneDeviationTolerance_m;
  const auto lane_at = [&](double y) { return std::clamp(road.LaneAt(y), 1, road.lane_count()); };
  const int body_right = lane_at(std::min(y_lo, y_lo - 0.5 * ego_width_m + inset));
  const int body_left = lane_at(std::max(y_hi, y_hi + 0.5 * ego_width_m - inset));
  const auto [given_lo, given_hi] = DecisionLanes();
  // A committed change may not go back: the part of the body still over the source lane does
  // not widen the corridor toward it; only the room the car needs to stop a lateral motion
  // toward the source lane is given (below), so the first solves stay feasible.
  const bool back_is_right = committed_ && manoeuvre_source_lane_ < manoeuvre_target_lane_;
  const bool back_is_left = committed_ && manoeuvre_source_lane_ > manoeuvre_target_lane_;
  const int a = back_is_right ? given_lo : std::min(given_lo, body_right);
  const int b = back_is_left ? given_hi : std::max(given_hi, body_left);
  const double half_lane = 0.5 * road.lane_width_m();
  // A car beyond these (the plant strays from the plan) may stay where it is but not go farther
  // out: the problem widens its bounds to the present Y only. Widening by the car's outward
  // lateral speed instead lets it walk out of its lane step by step (it did).
  double lo = road.LaneCenterY(a) - half_lane + reach;
  double hi = road.LaneCenterY(b) + half_lane - reach;
  if (back_is_right) lo = std::min(lo, y_lo);
  if (back_is_left) hi = std::max(hi, y_hi);
  // A car wider than its lane (less the overhang) gets its lane centre: min < max must hold.
  const double mid = 0.5 * (lo + hi);
  const double min_y = std::max(road_min_y_m_, std::min(lo, mid - 1e-3));
  const double max_y = std::min(road_max_y_m_, std::max(hi, mid + 1e-3));
  mpc_->SetLateralBounds(min_y, max_y);
}

ControlInput MpcController::Step(const EgoObservation& obs) {
  if (!obs.scene || !obs.vehicle) throw std::invalid_argument("MpcController::Step: observation without scene or vehicle");
  const Highway& road = obs.scene->highway;
  if (!mpc_) {
    MpcSettings s = options_.mpc;
    s.ego_geometry = obs.vehicle->geometry;
    s.min_y_m = road.RightEdgeY() + 0.5 * obs.vehicle->geometry.width_m;
    s.max_y_m = road.LeftEdgeY() - 0.5 * obs.vehicle->geometry.width_m;
    road_min_y_m_ = s.min_y_m;
    road_max_y_m_ = s.max_y_m;
    mpc_ = std::make_unique<NonlinearMpc>(DynamicBicycle(*obs.vehicle, options_.mpc_model), s);
    planner_.emplace(options_.planner, DefaultSafeDistanceModel(), road);
  }
  if (lane_ == 0) lane_ = road.NearestLane(obs.ego.y_m);
  if (!predictor_) {
    predictor_ = factory_(obs);
    if (!predictor_) throw std::runtime_error("MpcController: the predictor factory returned null");
  }

  const MpcSettings& s = mpc_->settings();
  std::vector<double> times;
  times.reserve(s.horizon_steps);
  for (int k = 1; k <= s.horizon_steps; ++k) times.push_back(obs.time_s + k * s.step_s);

  MpcStepLog log;
  log.t_s = obs.time_s;
  log.ego = obs.ego;
  log.predictions = Predict(obs, times, log);
  Decide(obs, log.predictions, log);
  if (options_.confine_to_lanes) ConfineToLanes(road, obs);

  // Car following in the lanes the decision layer gives the MPC.
  log.reference_speed_mps = obs.desired_speed_mps;
  if (options_.follow_leader) {
    const auto [lo, hi] = DecisionLanes();
    log.reference_speed_mps = FollowingSpeed(obs.time_s, obs.ego, obs.vehicle->geometry, obs.desired_speed_mps, log.predictions,
                                             road, lo, hi, planner_->safe_distance_model(),
                                             options_.follow_gap_closing_time_s, options_.follow_time_margin_s);
  }

  MpcSolution sol;
  if (manoeuvre_) {
    const CubicLaneChangeReference ref(*manoeuvre_, log.reference_speed_mps);
    sol = mpc_->Solve(obs.time_s, mpc_->StateVector(obs.ego), obs.last_input, ref, log.predictions);
  } else {
    const ConstantLaneReference ref(road.LaneCenterY(lane_), log.reference_speed_mps);
    sol = mpc_->Solve(obs.time_s, mpc_->StateVector(obs.ego), obs.last_input, ref, log.predictions);
  }
  log.stats = sol.stats;
  log.plan_times_s = sol.times_s;
  log.plan_states = sol.states;
  log.plan_inputs = sol.inputs;
  if (manoeuvre_ && sol.states.rows() > 0 && std::isfinite(sol.states(sol.states.rows() - 1, DynamicBicycle::kY))) {
    const int last = static_cast<int>(sol.states.rows()) - 1;
    const double toward_target = manoeuvre_target_lane_ > manoeuvre_source_lane_ ? 1.0 : -1.0;
    plan_shortfall_m_ = toward_target * (manoeuvre_->Sample(sol.times_s(last)).y_m - sol.states(last, DynamicBicycle::kY));
  }
  if (sol.times_s.size() > 1 && sol.states.rows() == sol.times_s.size()) {
    const Trajectory plan = PlanTrajectory(sol);
    if (plan.size() > 1) {
      const RiskSummary risk = PredictedRisk(plan, obs.vehicle->geometry, log.predictions, times,
                                             *DefaultSafeDistanceModel());
      log.rai_gap_predicted = risk.max_rai_gap;
      log.rai_field_predicted = risk.max_rai_field;
    }
  }
  log_.push_back(std::move(log));
  return sol.first_input;
}

}  // namespace safelane
