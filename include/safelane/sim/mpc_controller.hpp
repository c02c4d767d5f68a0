#pragma once
// The MPC variants of the closed loop (LSTM-MPC, NIO-MPC, CV-MPC, oracle-MPC): one controller,
// differing only in the Predictor it is given (docs/closed-loop.md). Each control period:
//   1. the predictor forecasts every observed vehicle within obstacle_range_m on the MPC's grid
//      t0 + k dt, k = 0..N;
//   2. the decision layer (safelane/planning/lane_change_decision.hpp) keeps the lane, or, when the scenario's target lane differs from the
//      ego's lane, asks the lane-change planner (cubic path tuned with NLopt, Gipps distances on
//      the predicted trajectories) for a plan every replan_period_s; an accepted plan that starts
//      now becomes the reference; a change whose gap closes is aborted while the ego has not yet
//      crossed into the target lane: on every step the rest of the planned path is checked
//      against the new predictions, and the change is given up when some vehicle it overlaps
//      would come closer than abort_safe_distance_fraction of the Gipps distance (hysteresis:
//      the planner accepted it with the full distance plus a buffer); once the ego's centre has
//      crossed the marking into the target lane, or cannot stop before it (the point of no return,
//      LaneChangeDecisionOptions::commit_after_crossing) the change is no longer aborted: the source
//      lane leaves the MPC's corridor and the target lane's traffic is handled longitudinally;
//   3. the nonlinear MPC (dynamic bicycle, Gipps keep-out constraints against the predictions,
//      less the vehicles behind in the ego's lane, which the decision layer leaves to their
//      drivers: LaneChangeDecisionOptions::ignore_followers_in_lane) tracks that reference; its first input is applied. Solver trouble falls back as the MPC
//      documents (shifted plan, or braking in lane) and is logged.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "safelane/control/mpc.hpp"
#include "safelane/planning/lane_change_decision.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/prediction/predictor.hpp"
#include "safelane/sim/controller.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// MpcSettings::DynamicDefault with the CPU-time limit lifted (iteration limit kept: the
/// closed loop's results must not depend on the machine's load), the whole iteration budget
/// for the primal-dual warm start (warm_start_max_iter = max_iter), tol = 1e-4, termination at
/// the first acceptable iterate (optimality 1e-3, constraints 1e-4), warm-start pushes off the
/// bounds of 1e-9 instead of 1e-6 and the speed along the road in the cost (the definition
/// says why).
MpcSettings ClosedLoopMpcSettings();

struct MpcControllerOptions {
  /// MPC settings; road bounds are set from the scenario's highway at the first step. The
  /// closed loop bounds each solve by iterations only (no CPU-time limit), so results are
  /// reproducible bit for bit on any machine load; the benchmark reports the real-time margin.
  MpcSettings mpc = ClosedLoopMpcSettings();
  /// The MPC's prediction model (the ego's own vehicle parameters, these options); the plant
  /// keeps its own. MpcDynamicBicycleOptions() says why it blends up to 10 m/s.
  DynamicBicycleOptions mpc_model = MpcDynamicBicycleOptions();
  LaneChangePlannerParameters planner;
  double obstacle_range_m = 150.0;  ///< vehicles farther than this (along x) are not given to the MPC
  /// A predicted track is rejected (and replaced by a constant-velocity prediction from the
  /// vehicle's observed present) when the predictor throws (all tracks of the step), returns
  /// the wrong number of tracks, a point is non-finite, its times are not the MPC's grid,
  /// or it moves farther from the present position than this speed times the lead time (plus
  /// 5 m): no road vehicle does. Project choice, above any speed a scenario allows (60 m/s).
  double max_plausible_speed_mps = 80.0;
  /// A predicted track is also rejected (replaced likewise) when it goes back along the road by
  /// more than this from the farthest point it has reached, the observed present included: no
  /// vehicle of the scenarios reverses, yet a network's forecast of a vehicle braking to a crawl
  /// can go back toward the ego, and the MPC then brakes for a vehicle about to drive on
  /// (docs/closed-loop.md, "Jerk"). Project choice: above the few centimetres a network's
  /// positions wiggle by at a standstill.
  double max_plausible_reversal_m = 1.0;
  /// At the step a lane change starts or is given up, start the solve from a guess that drives
  /// the new reference (MpcStart::kTrackReference) when its objective is below the shifted
  /// plan's, which still drives the old one. Off by default: over the lane-change family it
  /// shortened some starts and lengthened others (docs/mpc.md, "The lane-change start").
  bool track_reference_at_reference_jump = false;
  /// The decision layer's rules (gap acceptance, abort, point of no return, corridor, car
  /// following: safelane/planning/lane_change_decision.hpp); in files, fields of this section.
  LaneChangeDecisionOptions decision;
  void Validate(const std::string& prefix = "mpc_controller") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("mpc", s.mpc);
    v("mpc_model", s.mpc_model);
    v("planner", s.planner);
    v("obstacle_range_m", s.obstacle_range_m);
    v("max_plausible_speed_mps", s.max_plausible_speed_mps);
    v("max_plausible_reversal_m", s.max_plausible_reversal_m);
    v("track_reference_at_reference_jump", s.track_reference_at_reference_jump);
    LaneChangeDecisionOptions::VisitFields(v, s.decision);
  }
};

/// What the controller did at one control step (for the metrics and the CSVs).
struct MpcStepLog {
  double t_s = 0.0;
  VehicleState ego;                ///< the plant's state the controller planned from
  SolveStats stats;
  std::string decision;            ///< "keep-lane", "changing", "waiting-for-gap", "aborted"
  /// Which rule changed the decision at this step (empty: none did): "started" (the planner's
  /// plan was accepted), "abort-gap-closing" (RemainingMargin below zero before the point of
  /// no return), "abort-mpc-turned-back" (the MPC's plan ended over half a lane short of the
  /// path), "committed" (the centre crossed into the target lane), "completed" (the path ended
  /// with the car settled in the target lane).
  std::string decision_rule;
  int reference_lane = 0;          ///< lane whose centre the reference ends in
  double rai_gap_predicted = 0.0;  ///< max over the horizon: planned ego vs predicted obstacles
  double rai_field_predicted = 0.0;
  double planner_ms = 0.0;         ///< 0 when the planner was not called
  /// The learned planner's plan at this step, corrected (DecisionRecord::plan_outcome): "learned",
  /// "learned-delayed", "cubic-fallback", "rejected"; empty with the cubic planner or no plan.
  std::string plan_outcome;
  /// The lateral position of the lane change's reference at this step's time (either planner's
  /// manoeuvre), NaN while keeping a lane: with `ego` the tracking error of the change.
  double reference_y_m = std::numeric_limits<double>::quiet_NaN();
  /// The forecasts of every vehicle in range (MPC grid); the MPC's keep-out constraints are
  /// built from those LaneChangeDecision::MpcObstacles keeps (followers_ignored left out).
  std::vector<VehicleTrack> predictions;
  int prediction_faults = 0;       ///< tracks the predictor got wrong (non-finite, absurd), replaced by constant velocity
  std::string prediction_fault;    ///< what was wrong with the first of them
  double reference_speed_mps = 0.0;  ///< the speed the MPC's reference asked for (FollowingSpeed)
  /// Vehicles behind the ego in its kept lane left out of the MPC's keep-out constraints
  /// (LaneChangeDecisionOptions::ignore_followers_in_lane); `predictions` still holds them.
  int followers_ignored = 0;
  /// The MPC's plan at this step (MpcSolution: times t0 + k dt, (N+1) x 6 dynamic-bicycle
  /// states, N x 2 inputs [steering, acceleration]): what it intended, or the fallback's plan.
  Eigen::VectorXd plan_times_s;
  Eigen::MatrixXd plan_states;
  Eigen::MatrixXd plan_inputs;
};

class MpcController : public EgoController {
 public:
  /// Makes the predictor at the first step of an episode from what the ego sees: the oracle
  /// needs the episode's world, which exists only once the episode runs.
  using PredictorFactory = std::function<std::shared_ptr<const Predictor>(const EgoObservation&)>;

  /// The variant's name is "<predictor name>-mpc".
  MpcController(std::shared_ptr<const Predictor> predictor, const MpcControllerOptions& options = {});
  /// `predictor_name` names the variant before the factory has run.
  MpcController(PredictorFactory factory, std::string predictor_name, const MpcControllerOptions& options = {});
  ~MpcController() override;
  std::string name() const override;
  void Reset() override;
  ControlInput Step(const EgoObservation& obs) override;

  const std::vector<MpcStepLog>& log() const { return log_; }
  /// The log, moved out (the controller's is empty afterwards, as after Reset).
  std::vector<MpcStepLog> TakeLog() { return std::move(log_); }
  /// Null before the first step when made by a factory.
  const Predictor* predictor() const { return predictor_.get(); }
  int lane_changes_started() const { return decision_ ? decision_->changes_started() : 0; }
  int aborts() const { return decision_ ? decision_->aborts() : 0; }

 private:
  std::vector<VehicleTrack> Predict(const EgoObservation& obs, const std::vector<double>& times, MpcStepLog& log) const;
  /// What the decision layer sees of the observation.
  static DecisionInput DecisionInputOf(const EgoObservation& obs);
  /// Solves this step's MPC problem along the decision's reference (the change or the lane).
  MpcSolution SolveAlongDecision(const EgoObservation& obs, const MpcStepLog& log, const std::vector<VehicleTrack>& obstacles);

  std::shared_ptr<const Predictor> predictor_;
  PredictorFactory factory_;
  std::string predictor_name_;
  MpcControllerOptions options_;
  std::unique_ptr<NonlinearMpc> mpc_;
  double road_min_y_m_ = 0.0, road_max_y_m_ = 0.0;  ///< the road edges' bounds on the ego centre
  std::optional<LaneChangeDecision> decision_;  ///< made with the MPC, at the first step
  std::vector<MpcStepLog> log_;
};

}  // namespace safelane
