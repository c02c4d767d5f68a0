#pragma once
// A human lane change re-planned by the toolkit and tracked in closed loop
// (docs/lane-change-analysis.md):
//  1. the planner (cubic path of the paper's eq. 2 tuned with NLopt, planning/lane_change_planner.hpp)
//     starts from the human's smoothed state at the detected start (position, speed, heading),
//     plans to the human's lateral offset at the detected end, at constant speed, starting now
//     (no start delay: the human had already chosen the moment), with the leader the data
//     records (gap, estimated speed) as a constant-velocity predicted obstacle in the source lane;
//     when the planner rejects that gap, the change is re-planned without the leader and
//     flagged (the comfort comparison still exists; the rejection is counted);
//  2. the plan is tracked by the toolkit's nonlinear MPC (control/mpc.hpp, the closed loop's
//     settings, sim/mpc_controller.hpp) on the SUNDIALS CVODE-integrated dynamic bicycle of the
//     BMW 320i (sim/ego_plant.hpp) at 10 Hz, from the human's start state, for the planned
//     duration plus tail_s; the tracking error is the lateral and heading deviation of the
//     simulated vehicle from the planned path at the vehicle's own x (a path error, not a
//     time-delay error).
// The frame of each comparison is local: a two-lane road whose lane centres are the human's
// start and end lateral positions (lane width = |offset|), so the planner's "target lane
// centre" is exactly the human's end.
#include <string>
#include <vector>

#include "safelane/analysis/lane_change_detection.hpp"
#include "safelane/control/mpc.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/sim/ego_plant.hpp"

namespace safelane {

struct LaneChangeComparisonOptions {
  /// The planner: its defaults, except that the change starts now (max_start_delay_s = 0).
  LaneChangePlannerParameters planner = DefaultComparisonPlanner();
  /// The MPC: the closed loop's settings (no CPU-time limit) with at most 30 Ipopt iterations
  /// per solve; road bounds are set from the local two-lane road plus road_margin_m on either side.
  MpcSettings mpc;
  /// The MPC's prediction model (MpcDynamicBicycleOptions() says why it is not the plant's).
  DynamicBicycleOptions mpc_model = MpcDynamicBicycleOptions();
  EgoPlantOptions plant;
  VehicleParameters vehicle = VehicleParameters::Bmw320i();
  double road_margin_m = 1.0;        ///< lateral room beyond the two lane centres' lanes (project choice)
  double tail_s = 1.0;               ///< closed loop runs to the planned end + this
  double comfort_sample_step_s = 0.01;  ///< sampling of the planned path's y_tt, y_ttt
  double leader_length_m = 4.508;    ///< the leader's length when the data has none (BMW 320i as a typical car)
  bool closed_loop = true;           ///< false: plan only (no MPC)
  double target_tolerance_m = 0.5;   ///< reached_target: final |Y - target| below this (project choice)
  /// Smoothing of the simulated vehicle's y(t) for its comfort figures: set it to the
  /// detector's, so the simulated and the human change are measured the same way.
  SavitzkyGolayOptions smoothing;
  void Validate(const std::string& prefix = "comparison") const;
  static LaneChangePlannerParameters DefaultComparisonPlanner();
  LaneChangeComparisonOptions();
};

struct ComfortFigures {
  double duration_s = 0.0;
  double distance_m = 0.0;
  double peak_lat_acc_mps2 = 0.0, rms_lat_acc_mps2 = 0.0;
  double peak_lat_jerk_mps3 = 0.0, rms_lat_jerk_mps3 = 0.0;
};

struct TrackingError {
  double lateral_rms_m = 0.0, lateral_max_m = 0.0;
  double heading_rms_rad = 0.0, heading_max_rad = 0.0;
  int steps = 0;
  int mpc_not_solved = 0;     ///< steps whose solve did not reach Solved/SolvedAcceptable
  int mpc_fallbacks = 0;      ///< steps that applied a fallback
  bool plant_ok = true;       ///< CVODE never failed
  double peak_lat_acc_mps2 = 0.0;  ///< of the simulated vehicle (road frame, differences of dY/dt)
  double mean_solve_ms = 0.0;
  std::string first_failure;  ///< status and message of the first solve that did not succeed
  /// The change was executed: at the end of the run the vehicle is within
  /// `LaneChangeComparisonOptions::target_tolerance_m` of the target offset and has passed the
  /// plan's end (the path error alone does not show a vehicle that braked in lane).
  bool reached_target = false;
  double final_lateral_error_m = 0.0;  ///< |Y(end) - target y|
  double lateral_time_rms_m = 0.0;     ///< RMS of Y(t) - y_ref(t): the error against the time-parametrised reference
};

/// One sample of the overlay figures (local frame: x from the human's start).
struct ComparisonSample {
  double t_s, x_m, y_m;
};

struct PlannedComparison {
  bool planned = false;            ///< a plan exists (with the leader, or without after a rejection)
  bool leader_constrained = false; ///< the data had a leader ahead and it was given to the planner
  bool gap_rejected_with_leader = false;  ///< the planner rejected the change with the leader
  std::string status;              ///< planner status of the plan used
  std::string message;
  ComfortFigures human;
  ComfortFigures plan;
  bool tracked = false;
  TrackingError tracking;
  /// The simulated vehicle's y(t) (10 Hz) measured like the human's (Savitzky-Golay with
  /// `smoothing`) over the planned [start, end]: what a passenger of the tracked plan feels,
  /// including the jerk at the cubic's ends that the analytic plan figures leave out.
  ComfortFigures tracked_comfort;
  std::vector<ComparisonSample> human_path, planned_path, simulated_path;  ///< for plots
};

/// The frame of the header for the change `h`: the local two-lane road, the planner's request
/// from the human's start (ego centre at x = -L/2, the front at the origin), and the recorded
/// leader (when the data has one) as a constant-speed track in the source lane.
struct ComparisonScene {
  Highway road;
  LaneChangeRequest request;
  std::vector<VehicleTrack> leader;
};
ComparisonScene SceneOfChange(const LateralTrack& track, const HumanLaneChange& h, const LaneChangeComparisonOptions& options);

/// Plans (and tracks) the change `h` of `track`. Never throws for planner or solver outcomes
/// (statuses); throws InvalidParameter on invalid options.
PlannedComparison ComparePlanned(const LateralTrack& track, const HumanLaneChange& h,
                                 const LaneChangeComparisonOptions& options = {});

/// The comfort figures of an accepted plan over [start, end] of its cubic (analytic y_tt and
/// y_ttt of the reference, sampled every `step_s`; the steps of y_tt at the two ends of the
/// cubic are not jerk samples: the analytic jerk inside the cubic is reported).
ComfortFigures PlanComfort(const LaneChangePlan& plan, double step_s);

}  // namespace safelane
