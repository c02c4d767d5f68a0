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
  // (LaneChangeDecisionOptions::confine_to_lanes) it cannot.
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
  // The primal attempts (the start of a lane change, where new vehicles enter the NLP, and the
  // retries) may not raise the barrier parameter above its initial value: unbounded, Ipopt's
  // adaptive strategy raised it there and crawled with a heavily regularised Hessian
  // (docs/mpc.md, "The lane-change start").
  s.ipopt.primal_mu_max = s.ipopt.mu_init;
  return s;
}

void MpcControllerOptions::Validate(const std::string& prefix) const {
  mpc.Validate(prefix + ".mpc");
  mpc_model.Validate(prefix + ".mpc_model");
  planner.Validate(prefix + ".planner");
  detail::RequirePositive(obstacle_range_m, prefix + ".obstacle_range_m");
  detail::RequirePositive(max_plausible_speed_mps, prefix + ".max_plausible_speed_mps");
  detail::RequirePositive(max_plausible_reversal_m, prefix + ".max_plausible_reversal_m");
  decision.Validate(prefix);  // the decision's fields are in this section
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
  if (decision_) decision_->Reset();
  if (factory_) predictor_.reset();  // the next episode's world may differ
  log_.clear();
}

std::vector<VehicleTrack> MpcController::Predict(const EgoObservation& obs, const std::vector<double>& times,
                                                 MpcStepLog& log) const {
  PredictionScene near;
  near.time_s = obs.scene->time_s;
  near.highway = obs.scene->highway;
  near.ego = obs.scene->ego;  // a neighbour of the others for the social model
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

DecisionInput MpcController::DecisionInputOf(const EgoObservation& obs) {
  DecisionInput in;
  in.time_s = obs.time_s;
  in.period_s = obs.period_s;
  in.ego = obs.ego;
  in.ego_geometry = obs.vehicle->geometry;
  in.last_accel_mps2 = obs.last_input.accel_mps2;
  in.target_lane = obs.target_lane;
  in.desired_speed_mps = obs.desired_speed_mps;
  return in;
}

MpcSolution MpcController::SolveAlongDecision(const EgoObservation& obs, const MpcStepLog& log,
                                              const std::vector<VehicleTrack>& obstacles) {
  const Eigen::VectorXd x0 = mpc_->StateVector(obs.ego);
  // A change started or given up at this step moves the lateral reference by a lane.
  const bool reference_jumped = log.decision_rule == "started" || log.decision == "aborted";
  const MpcStart start = options_.track_reference_at_reference_jump && reference_jumped ? MpcStart::kTrackReference
                                                                                         : MpcStart::kWarm;
  if (const LaneChangeManoeuvre* change = decision_->manoeuvre()) {
    const ManoeuvreReference ref(*change, log.reference_speed_mps);
    return mpc_->Solve(obs.time_s, x0, obs.last_input, ref, obstacles, start);
  }
  const ConstantLaneReference ref(obs.scene->highway.LaneCenterY(decision_->lane()), log.reference_speed_mps);
  return mpc_->Solve(obs.time_s, x0, obs.last_input, ref, obstacles, start);
}

// Phases of a step: the MPC and the decision layer made at the first step, the forecasts,
// the decision (gap acceptance, abort, commit) with the lanes and the speed it gives the MPC,
// the solve along the decision's reference, and what the plan says of the change and the risk.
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
    decision_.emplace(options_.decision, options_.planner, road, options_.mpc.max_lateral_accel_mps2);
  }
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
  const DecisionInput in = DecisionInputOf(obs);
  const DecisionRecord d = decision_->Decide(in, log.predictions);
  log.decision = d.decision;
  log.decision_rule = d.rule;
  log.reference_lane = d.reference_lane;
  log.planner_ms = d.planner_ms;
  log.plan_outcome = d.plan_outcome;
  if (const LaneChangeManoeuvre* change = decision_->manoeuvre()) log.reference_y_m = change->Sample(obs.time_s).y_m;
  if (options_.decision.confine_to_lanes) {
    const LateralBounds b = decision_->Bounds(in, road_min_y_m_, road_max_y_m_);
    mpc_->SetLateralBounds(b.min_y_m, b.max_y_m);
  }
  log.reference_speed_mps = decision_->ReferenceSpeed(in, log.predictions);

  const MpcSolution sol = SolveAlongDecision(obs, log, decision_->MpcObstacles(in, log.predictions, log.followers_ignored));
  log.stats = sol.stats;
  log.plan_times_s = sol.times_s;
  log.plan_states = sol.states;
  log.plan_inputs = sol.inputs;
  if (sol.states.rows() > 0) {
    const int last = static_cast<int>(sol.states.rows()) - 1;
    decision_->NotePlanEnd(sol.times_s(last), sol.states(last, DynamicBicycle::kY));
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
