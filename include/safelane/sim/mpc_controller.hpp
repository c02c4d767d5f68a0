#pragma once
// The MPC variants of the closed loop (LSTM-MPC, NIO-MPC, CV-MPC, oracle-MPC): one controller,
// differing only in the Predictor it is given (docs/closed-loop.md). Each control period:
//   1. the predictor forecasts every observed vehicle within obstacle_range_m on the MPC's grid
//      t0 + k dt, k = 0..N;
//   2. the decision layer keeps the lane, or, when the scenario's target lane differs from the
//      ego's lane, asks the lane-change planner (cubic path tuned with NLopt, Gipps distances on
//      the predicted trajectories) for a plan every replan_period_s; an accepted plan that starts
//      now becomes the reference; a change whose gap closes is aborted while the ego has not yet
//      crossed into the target lane: on every step the rest of the planned path is checked
//      against the new predictions, and the change is given up when some vehicle it overlaps
//      would come closer than abort_safe_distance_fraction of the Gipps distance (hysteresis:
//      the planner accepted it with the full distance plus a buffer); once the ego's centre has
//      crossed the marking into the target lane, or cannot stop before it (the point of no return,
//      MpcControllerOptions::commit_after_crossing) the change is no longer aborted: the source
//      lane leaves the MPC's corridor and the target lane's traffic is handled longitudinally;
//   3. the nonlinear MPC (dynamic bicycle, Gipps keep-out constraints against the predictions)
//      tracks that reference; its first input is applied. Solver trouble falls back as the MPC
//      documents (shifted plan, or braking in lane) and is logged.
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "safelane/control/mpc.hpp"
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
  double replan_period_s = 0.5;     ///< how often the decision layer asks the planner (project choice)
  double obstacle_range_m = 150.0;  ///< vehicles farther than this (along x) are not given to the MPC
  double abort_safe_distance_fraction = 0.7;  ///< abort below this share of the safe distance (project choice)
  double abort_check_step_s = 0.2;  ///< spacing of the abort check along the rest of the path
  /// The point of no return of a lane change: once the ego's centre is across the lane marking
  /// (Highway::LaneAt of its centre is the target lane), or would cross it before the car could
  /// stop its lateral motion (LateralStopY: y'^2 / (2 a_y,max) + 0.2 s of y'; otherwise an
  /// abort just short of the marking can carry the centre across it and back), the change is
  /// committed. It is no longer
  /// aborted, the MPC's lateral bounds leave out the source lane (the car may not go back
  /// farther than it is), and a closing gap in the target lane is resolved longitudinally, by
  /// the keep-out constraints and car following (follow_leader). Why: past the marking the car
  /// is more in the target lane than in the source lane and the vehicles there have begun to
  /// react to it; going back means a second crossing of the same marking, which drivers do not
  /// do (a change "undone" after 2-3 s in the target lane decided the comparison in the base
  /// lane change before this rule: docs/closed-loop.md). false: aborts allowed until the change
  /// completes (the toolkit before 2026-12-20).
  bool commit_after_crossing = true;
  /// A predicted track is rejected (and replaced by a constant-velocity prediction from the
  /// vehicle's observed present) when the predictor throws (all tracks of the step), returns
  /// the wrong number of tracks, a point is non-finite, its times are not the MPC's grid,
  /// or it moves farther from the present position than this speed times the lead time (plus
  /// 5 m): no road vehicle does. Project choice, above any speed a scenario allows (60 m/s).
  double max_plausible_speed_mps = 80.0;
  /// A predicted track is also rejected (replaced likewise) when it goes back along the road by
  /// more than this from the farthest point it has reached, the observed present included: no
  /// vehicle of the scenarios reverses. NIO-sim's forecasts of a truck braking to 1 m/s went
  /// back up to 8 m toward the ego (while forecasting positive speeds), and NIO-MPC braked at
  /// -6 m/s^2 for a vehicle that was about to drive on (docs/closed-loop.md, "Jerk"). Project
  /// choice: above the few centimetres a network's positions wiggle by at a standstill.
  double max_plausible_reversal_m = 1.0;
  /// The MPC's lateral bounds follow the decision layer: the ego's lane while it keeps (or waits
  /// to leave) it, source and target lane during a change. Lane changes are the decision
  /// layer's (gap acceptance, abort); without the confinement the MPC may also swerve into a
  /// free neighbouring lane on its own, which can end half beside the obstacle it avoids
  /// (docs/closed-loop.md, "Known limitations"). false: the whole road, as the MPC's settings.
  bool confine_to_lanes = true;
  /// How far the body may reach over the confining lane markings (the car stays a lane's
  /// width minus this from a centred car in the next lane; drivers' wander on a lane is a few
  /// tenths of a metre). Project choice.
  double lane_overhang_m = 0.2;
  /// Car following: the MPC's reference speed is FollowingSpeed, at most what the Gipps distance
  /// to the vehicles ahead in the corridor's lanes allows now, instead of the desired speed
  /// whatever the gap. With the desired speed the cost pushes every plan of a following car
  /// against its keep-behind constraint at the horizon's end (touching it at scattered stages
  /// where a network's forecast wiggles, which cost NIO-MPC 5-10 Ipopt iterations a step);
  /// with it the plan rests at the safe distance and the constraint stays the safety net
  /// (docs/closed-loop.md, "One controller, four predictors"). false: the desired speed.
  bool follow_leader = true;
  /// T of FollowingSpeed: a gap 5 m beyond the safe distance asks for 1 m/s more than the
  /// leader's speed (project choice: a gap error closed in about T).
  double follow_gap_closing_time_s = 5.0;
  /// h of FollowingSpeed: the gap aimed at is the Gipps distance plus h times the ego's speed
  /// (project choice). At h = 0, the safe distance itself, a follower rests where its keep-behind
  /// constraint binds: the moment the leader's forecast speed drops at a braking onset the
  /// constraint is violated and the command jumps (CV-MPC 0 to -3.1 m/s^2 in one step, LSTM-MPC
  /// to -6): the RMS jerk of LSTM-, NIO- and CV-MPC in the emergency-braking family was 1.9-2.0x
  /// the oracle's. With 0.6 s the gap has room for the first tenths of a second of the braking,
  /// the command ramps, and the jerk is 1.3x the oracle's, with more distance kept
  /// (docs/closed-loop.md, "Jerk").
  double follow_time_margin_s = 0.6;
  void Validate(const std::string& prefix = "mpc_controller") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("mpc", s.mpc);
    v("mpc_model", s.mpc_model);
    v("planner", s.planner);
    v("replan_period_s", s.replan_period_s);
    v("obstacle_range_m", s.obstacle_range_m);
    v("abort_safe_distance_fraction", s.abort_safe_distance_fraction);
    v("abort_check_step_s", s.abort_check_step_s);
    v("commit_after_crossing", s.commit_after_crossing);
    v("max_plausible_speed_mps", s.max_plausible_speed_mps);
    v("max_plausible_reversal_m", s.max_plausible_reversal_m);
    v("confine_to_lanes", s.confine_to_lanes);
    v("lane_overhang_m", s.lane_overhang_m);
    v("follow_leader", s.follow_leader);
    v("follow_gap_closing_time_s", s.follow_gap_closing_time_s);
    v("follow_time_margin_s", s.follow_time_margin_s);
  }
};

/// The speed to ask of the MPC behind the vehicles ahead (MpcControllerOptions::follow_leader):
///   v_ref = min(desired, max(0, min over leaders of v_l + (d - d_safe(v, v_l) - h v) / T)),
/// over the predicted vehicles whose position at `t_s` is ahead of the ego's centre (d the
/// centre-to-centre distance along x) and in one of the lanes lane_lo..lane_hi; d_safe the
/// safe-distance model's centre-to-centre distance (Gipps with both lengths), v the ego's speed,
/// v_l the leader's predicted speed at t_s. The desired speed when there is no such vehicle.
double FollowingSpeed(double t_s, const VehicleState& ego, const VehicleGeometry& ego_geometry, double desired_speed_mps,
                      const std::vector<VehicleTrack>& predicted, const Highway& road, int lane_lo, int lane_hi,
                      const SafeDistanceModel& model, double closing_time_s, double time_margin_s);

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
  std::vector<VehicleTrack> predictions;  ///< what the MPC planned against (MPC grid)
  int prediction_faults = 0;       ///< tracks the predictor got wrong (non-finite, absurd), replaced by constant velocity
  std::string prediction_fault;    ///< what was wrong with the first of them
  double reference_speed_mps = 0.0;  ///< the speed the MPC's reference asked for (FollowingSpeed)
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
  int lane_changes_started() const { return changes_started_; }
  /// How far the plant may stray beyond a planned Y bound before its body counts as in the next
  /// lane (model mismatch between the MPC's and the plant's dynamics). Project choice.
  static constexpr double kLaneDeviationTolerance_m = 0.3;
  int aborts() const { return aborts_; }

 private:
  std::vector<VehicleTrack> Predict(const EgoObservation& obs, const std::vector<double>& times, MpcStepLog& log) const;
  void Decide(const EgoObservation& obs, const std::vector<VehicleTrack>& predicted, MpcStepLog& log);
  /// Smallest (centre gap - fraction x safe distance) along the rest of the manoeuvre against
  /// the predicted vehicles it overlaps laterally; +inf when none.
  double RemainingMargin(const EgoObservation& obs, const std::vector<VehicleTrack>& predicted) const;
  /// The lanes the decision layer gives the MPC, lowest and highest: the kept lane, source and
  /// target of a change, or the target alone once the change is committed.
  std::pair<int, int> DecisionLanes() const;
  /// Sets the MPC's Y bounds for this step (options_.confine_to_lanes).
  void ConfineToLanes(const Highway& road, const EgoObservation& obs);
  /// Where the car's centre would come to rest laterally: Y plus the signed distance it needs
  /// to stop its lateral motion (y'^2 / (2 a_y,max) plus 0.2 s at y' for the steering to turn).
  double LateralStopY(const EgoObservation& obs) const;
  /// Distance from the car's centre to its allowed outer edge (half width less the overhang).
  double LaneReach(double ego_width_m) const;
  /// Whether the car's centre is within `lane`'s corridor and can stop its lateral motion there.
  bool InLaneCorridor(const Highway& road, const EgoObservation& obs, int lane) const;

  std::shared_ptr<const Predictor> predictor_;
  PredictorFactory factory_;
  std::string predictor_name_;
  MpcControllerOptions options_;
  std::unique_ptr<NonlinearMpc> mpc_;
  double road_min_y_m_ = 0.0, road_max_y_m_ = 0.0;  ///< the road edges' bounds on the ego centre
  std::optional<LaneChangePlanner> planner_;
  std::optional<LaneChangeReference> manoeuvre_;  ///< the accepted lane change being driven
  /// How far short of the path's end, toward the source lane, the last solve of the change
  /// planned to end [m]; more than half a lane: the MPC turned back and the change is aborted.
  double plan_shortfall_m_ = 0.0;
  int manoeuvre_source_lane_ = 0;
  int manoeuvre_target_lane_ = 0;
  bool committed_ = false;        ///< the change being driven is past its point of no return
  int lane_ = 0;                  ///< the lane the ego is keeping (or leaving)
  double next_plan_s_ = 0.0;
  int changes_started_ = 0;
  int aborts_ = 0;
  std::vector<MpcStepLog> log_;
};

}  // namespace safelane
