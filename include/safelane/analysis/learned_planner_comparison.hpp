#pragma once
// The learned lane-change planner (planning/lstm_lane_change_planner.hpp) and the cubic planner
// against the drivers (docs/lane-change-planner.md): for every lane change of one split (the
// test split by default) that has a situation window (analysis/lane_change_training_data.hpp),
//  - the drivers' change: the detector's smoothed lateral position from the detected start to
//    the detected end, held at its end value after it;
//  - the cubic plan of the existing comparison (ComparePlanned of analysis/planner_vs_drivers.hpp,
//    plan only: the human's start state and end offset, the recorded leader, re-planned without
//    it when it rejects that gap);
//  - the LSTM plan of the change's situation window, W f(t) (its duration clamped as the
//    model's);
// all in the change's local frame (lateral position from the start, towards the target lane).
// Figures per change and planner:
//  - lateral-profile RMSE against the driver: sqrt of the mean over t = 0, dt, ... up to the
//    longer of the two durations of (y_plan(t) - y_driver(t))^2, each held after its end;
//  - peak and RMS lateral acceleration, peak lateral jerk over [0, duration]: the plans' y(t),
//    sampled every dt, held before the start and after the end, differentiated by the
//    detector's Savitzky-Golay filter (the drivers' figures are the detector's own, on the
//    recorded track), so the three are measured alike;
//  - duration;
//  - the safety penalty of the loss (the drivers' and the LSTM's plans; the cubic's is checked
//    by its own planner).
// The rule-based check (planning/learned_plan_correction.hpp) of the LSTM's plan, and of the
// driver's own change, against the recorded leader in the comparison's scene (SceneOfChange):
// the LSTM's plan kept, delayed, replaced by the cubic planner (the closed loop's planner
// parameters: it may delay the start) or rejected; each correction is recorded.
// The summary gives, per planner, the mean with a percentile-bootstrap 95 % interval
// (core/statistics.hpp) and the median of each figure, and the paired difference of the RMSEs.
#include <string>
#include <vector>

#include "safelane/analysis/lane_change_training_data.hpp"
#include "safelane/analysis/planner_vs_drivers.hpp"
#include "safelane/core/statistics.hpp"
#include "safelane/planning/learned_plan_correction.hpp"
#include "safelane/planning/lstm_lane_change_planner.hpp"

namespace safelane {

struct LearnedPlannerComparisonOptions {
  LaneChangeTrainingDataOptions data;     ///< window and profile settings: the model's are used
  LaneChangeComparisonOptions cubic;      ///< the existing comparison's planner (closed loop off)
  int split = 2;                          ///< 0 train, 1 validation, 2 test; -1 all
  double sample_step_s = 0.1;             ///< the track's rate
  double coverage = 0.95;
  int bootstrap_resamples = 4000;
  std::uint64_t bootstrap_seed = 1;
  LearnedPlanCorrectionOptions correction;
  void Validate(const std::string& prefix = "lc_planner_comparison") const;
  LearnedPlannerComparisonOptions();
};

struct PlanFigures {
  bool planned = false;
  double rmse_m = 0.0;               ///< against the driver (0 for the driver)
  double duration_s = 0.0;
  double peak_lat_acc_mps2 = 0.0, rms_lat_acc_mps2 = 0.0, peak_lat_jerk_mps3 = 0.0;
  double safety_penalty_m2 = 0.0;    ///< the loss's safety term (NaN for the cubic)
};

struct LearnedPlannerRecord {
  int vehicle_id = 0;
  double start_time_s = 0.0;
  int direction = 0;
  double lane_width_m = 0.0;
  bool leader = false;
  std::string cubic_status;
  bool cubic_gap_rejected_with_leader = false;
  PlanFigures driver, cubic, lstm;
  LearnedPlanCorrection correction;   ///< of the LSTM's plan against the recorded leader
  LearnedPlanMargin driver_check;     ///< the same check of the driver's own change
  std::vector<double> t_s, driver_y_m, cubic_y_m, lstm_y_m;  ///< the sampled profiles (local frame)
};

struct FigureSummary {
  BootstrapInterval mean;
  double median = 0.0;
};

struct PlannerSummary {
  int count = 0;
  FigureSummary rmse_m, duration_s, peak_lat_acc_mps2, rms_lat_acc_mps2, peak_lat_jerk_mps3, safety_penalty_m2;
};

struct LearnedPlannerComparison {
  std::vector<LearnedPlannerRecord> records;
  int changes = 0;                 ///< detected in the split's tracks
  int without_window = 0;          ///< too early in their track for a situation window
  PlannerSummary driver, cubic, lstm;  ///< cubic: over the changes it planned; the others: all
  int cubic_planned = 0;
  BootstrapInterval rmse_lstm_minus_cubic_m;  ///< paired, over the changes both planned
  int lstm_rmse_below_cubic = 0;
  /// Outcomes of the rule-based correction of the LSTM's plans: learned, learned-delayed,
  /// cubic-fallback, rejected (LearnedPlanOutcome order).
  int correction_outcomes[4] = {0, 0, 0, 0};
  int driver_violations = 0;  ///< drivers' own changes that fail the same check
};

/// Runs the comparison on the tracks of the options' split. Throws InvalidParameter on invalid
/// options or a model whose window or profile does not fit the data options.
LearnedPlannerComparison CompareLearnedPlanner(const std::vector<NgsimTrack>& tracks, const LstmLaneChangePlannerModel& model,
                                               const LearnedPlannerComparisonOptions& options = {});

}  // namespace safelane
