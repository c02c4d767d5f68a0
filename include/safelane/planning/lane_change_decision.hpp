#pragma once
// The lane-change decision layer between the planner and the MPC (docs/closed-loop.md): when to
// ask the planner for a change (gap acceptance), when to give a change up (abort) and when it is
// past its point of no return (commit), which lanes the MPC may use (the corridor), and the
// speed it is asked to drive behind the vehicles ahead (car following). The same rules for every
// predictor: the MPC variants differ only in the forecasts they are given.
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "safelane/core/fields.hpp"
#include "safelane/core/geometry.hpp"
#include "safelane/core/highway.hpp"
#include "safelane/core/state.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/planning/learned_plan_correction.hpp"
#include "safelane/planning/lstm_lane_change_planner.hpp"

namespace safelane {

/// Which planner plans the lane changes the decision layer starts.
enum class LaneChangePlannerKind {
  kCubic,  ///< the NLopt-tuned cubic (planning/lane_change_planner.hpp)
  kLstm,   ///< the learned planner (planning/lstm_lane_change_planner.hpp) with the rule-based correction
};
const char* ToString(LaneChangePlannerKind k);

struct LaneChangeDecisionOptions {
  double replan_period_s = 0.5;     ///< how often the decision layer asks the planner (project choice)
  double abort_safe_distance_fraction = 0.7;  ///< abort below this share of the safe distance (project choice)
  double abort_check_step_s = 0.2;  ///< spacing of the abort check along the rest of the path
  /// The point of no return of a lane change: once the ego's centre is across the lane marking
  /// (Highway::LaneAt of its centre is the target lane), or would cross it before the car could
  /// stop its lateral motion (LateralStopY: y'^2 / (2 a_y,max) + 0.2 s of y'; otherwise an
  /// abort just short of the marking can carry the centre across it and back), the change is
  /// committed. It is no longer aborted, the MPC's lateral bounds leave out the source lane (the
  /// car may not go back farther than it is), and a closing gap in the target lane is resolved
  /// longitudinally, by the keep-out constraints and car following (follow_leader). Why: past
  /// the marking the car is more in the target lane than in the source lane and the vehicles
  /// there have begun to react to it; going back means a second crossing of the same marking,
  /// which drivers do not do (a change "undone" after 2-3 s in the target lane decided the
  /// comparison in the base lane change before this rule: docs/closed-loop.md). false: aborts
  /// allowed until the change completes (the toolkit before 2026-12-20).
  bool commit_after_crossing = true;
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
  /// where a network's forecast wiggles, which costs Ipopt iterations at every step);
  /// with it the plan rests at the safe distance and the constraint stays the safety net
  /// (docs/closed-loop.md, "One controller, four predictors"). false: the desired speed.
  bool follow_leader = true;
  /// T of FollowingSpeed: a gap 5 m beyond the safe distance asks for 1 m/s more than the
  /// leader's speed (project choice: a gap error closed in about T).
  double follow_gap_closing_time_s = 5.0;
  /// h of FollowingSpeed: the gap aimed at is the Gipps distance plus h times the ego's speed
  /// (project choice). At h = 0, the safe distance itself, a follower rests where its keep-behind
  /// constraint binds: the moment the leader's forecast speed drops at a braking onset the
  /// constraint is violated and the command jumps in one step. With a margin the gap has room
  /// for the first tenths of a second of the braking and the command ramps into it (the choice
  /// of 0.6 s and what it costs in time: docs/closed-loop.md, "Jerk").
  double follow_time_margin_s = 0.6;
  /// The vehicles behind the ego's centre in the lane it is in for good (the lane it keeps, or
  /// the target lane once a change is committed) are not given to the MPC (MpcObstacles): their
  /// keep-out constraints ask the ego to keep the distance its follower needs, so a car behind
  /// and a braking leader ahead squeezed the plan, and the MPC accelerated toward the braking
  /// leader to get away from the car behind, at many Ipopt iterations per step
  /// (docs/closed-loop.md, "Followers left to their drivers"). Keeping the
  /// distance is the follower's duty (the rear vehicle's responsibility in RSS, Shalev-Shwartz
  /// et al. 2017, and in traffic law); before the point of no return the target lane's follower
  /// stays in the NLP (the cut-in must leave it its Gipps distance), and every vehicle stays in
  /// the risk measures. false: every vehicle in range (the toolkit before 2026-12-21).
  bool ignore_followers_in_lane = true;
  /// The planner of the changes (docs/lane-change-planner.md, "In the closed loop"). With kLstm
  /// the learned plan from the ego's last 1.8 s is checked and corrected against the forecasts
  /// (CorrectLearnedPlan: delayed, or replaced by the cubic planner's plan when no delay makes it
  /// safe); a change starts when the plan used starts now, as the cubic's. The abort, commit and
  /// completion rules are the same for both.
  LaneChangePlannerKind lane_change_planner = LaneChangePlannerKind::kCubic;
  /// The learned planner's model file, a shipped name (models/) or a path (with kLstm).
  std::string lc_planner_model = "lc-planner-ngsim";
  void Validate(const std::string& prefix = "decision") const;

  /// Every field by name, once (safelane/core/fields.hpp). MpcControllerOptions lists them in
  /// its own section (the configuration files keep one flat `controller` section).
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("replan_period_s", s.replan_period_s);
    v("abort_safe_distance_fraction", s.abort_safe_distance_fraction);
    v("abort_check_step_s", s.abort_check_step_s);
    v("commit_after_crossing", s.commit_after_crossing);
    v("confine_to_lanes", s.confine_to_lanes);
    v("lane_overhang_m", s.lane_overhang_m);
    v("follow_leader", s.follow_leader);
    v("follow_gap_closing_time_s", s.follow_gap_closing_time_s);
    v("follow_time_margin_s", s.follow_time_margin_s);
    v("ignore_followers_in_lane", s.ignore_followers_in_lane);
    v.Enum("lane_change_planner", s.lane_change_planner,
           FieldEnumNames<LaneChangePlannerKind>{{"cubic", LaneChangePlannerKind::kCubic}, {"lstm", LaneChangePlannerKind::kLstm}});
    v("lc_planner_model", s.lc_planner_model);
  }
};

/// The speed to ask of the MPC behind the vehicles ahead (LaneChangeDecisionOptions::follow_leader):
///   v_ref = min(desired, max(0, min over leaders of v_l + (d - d_safe(v, v_l) - h v) / T)),
/// over the predicted vehicles whose position at `t_s` is ahead of the ego's centre (d the
/// centre-to-centre distance along x) and in one of the lanes lane_lo..lane_hi; d_safe the
/// safe-distance model's centre-to-centre distance (Gipps with both lengths), v the ego's speed,
/// v_l the leader's predicted speed at t_s. The desired speed when there is no such vehicle.
double FollowingSpeed(double t_s, const VehicleState& ego, const VehicleGeometry& ego_geometry, double desired_speed_mps,
                      const std::vector<VehicleTrack>& predicted, const Highway& road, int lane_lo, int lane_hi,
                      const SafeDistanceModel& model, double closing_time_s, double time_margin_s);

/// What the decision layer sees at a control step.
struct DecisionInput {
  double time_s = 0.0;
  double period_s = 0.1;             ///< the control period
  VehicleState ego;
  VehicleGeometry ego_geometry;
  double last_accel_mps2 = 0.0;      ///< the acceleration command applied over the last period
  int target_lane = 0;               ///< the lane the scenario wants the ego in now
  double desired_speed_mps = 0.0;
};

/// What the decision layer did at a step (MpcStepLog holds it per step).
struct DecisionRecord {
  std::string decision;   ///< "keep-lane", "changing", "waiting-for-gap", "aborted"
  /// Which rule changed the decision (empty: none did): "started" (the planner's plan was
  /// accepted), "abort-gap-closing" (RemainingMargin below zero before the point of no return),
  /// "abort-mpc-turned-back" (the MPC's plan ended over half a lane short of the path),
  /// "committed" (the centre crossed into the target lane), "completed" (the path ended with
  /// the car settled in the target lane).
  std::string rule;
  int reference_lane = 0;  ///< lane whose centre the reference ends in
  double planner_ms = 0.0; ///< 0 when the planner was not called
  /// The learned planner's plan at this step (kLstm, when it was called): the outcome of its
  /// correction, "learned", "learned-delayed", "cubic-fallback" or "rejected" (ToString of
  /// LearnedPlanOutcome); empty otherwise.
  std::string plan_outcome;
};

/// The lateral bounds on the ego's centre the decision layer gives the MPC for a step.
struct LateralBounds {
  double min_y_m = -std::numeric_limits<double>::infinity();
  double max_y_m = std::numeric_limits<double>::infinity();
};

class LaneChangeDecision {
 public:
  /// `max_lateral_accel_mps2`: the MPC's bound, for the distance the car needs to stop a
  /// lateral motion (LateralStopY).
  LaneChangeDecision(const LaneChangeDecisionOptions& options, const LaneChangePlannerParameters& planner,
                     const Highway& road, double max_lateral_accel_mps2);

  /// Forgets the lane change being driven and the lane kept (a new episode).
  void Reset();
  /// Gap acceptance, commit, completion and abort for this step, against the forecasts.
  DecisionRecord Decide(const DecisionInput& in, const std::vector<VehicleTrack>& predicted);
  /// The lanes the MPC may use, lowest and highest: the kept lane, source and target of a
  /// change, or the target alone once the change is committed.
  std::pair<int, int> Lanes() const;
  /// The MPC's Y bounds for this step within the road's (confine_to_lanes), or the road's.
  LateralBounds Bounds(const DecisionInput& in, double road_min_y_m, double road_max_y_m) const;
  /// The speed the MPC's reference asks for (FollowingSpeed in Lanes(), or the desired speed).
  double ReferenceSpeed(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) const;
  /// The forecasts the MPC's keep-out constraints are built from: `predicted` less the vehicles
  /// behind the ego in its kept lane (ignore_followers_in_lane); `ignored` counts those left out.
  std::vector<VehicleTrack> MpcObstacles(const DecisionInput& in, const std::vector<VehicleTrack>& predicted,
                                         int& ignored) const;
  /// The MPC's plan of this step ends at (t, y): how far short of the path it ends, toward the
  /// source lane, decides the "abort-mpc-turned-back" rule at the next step.
  void NotePlanEnd(double t_s, double y_m);

  /// The lane change being driven, null when keeping a lane.
  const LaneChangeManoeuvre* manoeuvre() const { return manoeuvre_.get(); }
  int lane() const { return lane_; }
  int changes_started() const { return changes_started_; }
  int aborts() const { return aborts_; }
  /// The learned planner's model file (kLstm), else "".
  const std::string& lc_planner_model_file() const { return learned_file_; }
  /// The learned planner's situation window (LaneChangeExample::window) of a change from now to
  /// `target_y_m`, from the steps Decide has recorded (kLstm; at least one Decide before).
  LaneChangeExample Situation(double now_s, double target_y_m) const;
  const LaneChangeDecisionOptions& options() const { return options_; }
  const SafeDistanceModel& safe_distance_model() const { return planner_.safe_distance_model(); }
  /// How far the plant may stray beyond a planned Y bound before its body counts as in the next
  /// lane (model mismatch between the MPC's and the plant's dynamics). Project choice.
  static constexpr double kLaneDeviationTolerance_m = 0.3;

 private:
  void Abort(double t_s, const char* rule, DecisionRecord& r);
  /// Smallest (centre gap - fraction x safe distance) along the rest of the manoeuvre against
  /// the predicted vehicles it overlaps laterally; +inf when none.
  double RemainingMargin(const DecisionInput& in, const std::vector<VehicleTrack>& predicted) const;
  /// Where the car's centre would come to rest laterally: Y plus the signed distance it needs
  /// to stop its lateral motion (y'^2 / (2 a_y,max) plus 0.2 s at y' for the steering to turn).
  double LateralStopY(const VehicleState& ego) const;
  /// Distance from the car's centre to its allowed outer edge (half width less the overhang).
  double LaneReach(double ego_width_m) const;
  /// Whether the car's centre is within `lane`'s corridor and can stop its lateral motion there.
  bool InLaneCorridor(const DecisionInput& in, int lane) const;
  void DriveChange(const DecisionInput& in, const std::vector<VehicleTrack>& predicted, DecisionRecord& r);
  void KeepOrStartChange(const DecisionInput& in, const std::vector<VehicleTrack>& predicted, DecisionRecord& r);
  static std::shared_ptr<const LaneChangeManoeuvre> StartingNow(const LaneChangePlan& plan, double period_s);
  /// The learned planner's plan for `request`, corrected (kLstm); the manoeuvre to start now, or null.
  std::shared_ptr<const LaneChangeManoeuvre> PlanLearned(const DecisionInput& in, const LaneChangeRequest& request,
                                                         const std::vector<VehicleTrack>& predicted, DecisionRecord& r);
  /// One sample of the ego's recent past for the learned planner's situation window.
  struct PastNeighbour {
    bool present = false;
    double gap_m = 0.0, relative_speed_mps = 0.0;  ///< front to front, |gap| (its speed - own speed)
  };
  struct PastSample {
    double t_s = 0.0, speed_mps = 0.0, accel_mps2 = 0.0, y_m = 0.0, vy_mps = 0.0;
    PastNeighbour leader;
    /// The leaders and followers of the lanes to the left (+y, index 0) and to the right (1):
    /// the target lane's, once a change's direction is known.
    PastNeighbour side_leader[2], side_follower[2];
  };
  void RecordPast(const DecisionInput& in, const std::vector<VehicleTrack>& predicted);

  LaneChangeDecisionOptions options_;
  LaneChangePlanner planner_;
  Highway road_;
  double max_lateral_accel_mps2_;
  std::shared_ptr<const LaneChangeManoeuvre> manoeuvre_;  ///< the accepted lane change being driven
  std::shared_ptr<const LstmLaneChangePlannerModel> learned_;  ///< kLstm
  std::string learned_file_;
  std::deque<PastSample> past_;  ///< the last window of the ego (kLstm), oldest first
  /// How far short of the path's end, toward the source lane, the last solve of the change
  /// planned to end [m]; more than half a lane: the MPC turned back and the change is aborted.
  double plan_shortfall_m_ = 0.0;
  int source_lane_ = 0;
  int target_lane_ = 0;
  bool committed_ = false;  ///< the change being driven is past its point of no return
  int lane_ = 0;            ///< the lane the ego is keeping (or leaving); 0 before the first step
  double next_plan_s_ = 0.0;
  int changes_started_ = 0;
  int aborts_ = 0;
};

}  // namespace safelane
