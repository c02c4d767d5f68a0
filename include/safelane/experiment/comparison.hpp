#pragma once
// The paper's comparison (docs/closed-loop.md): one scenario, the same MPC, one predictor per
// variant (the built-ins "lstm", "nio", "cv", "oracle", model files and predictors registered by
// code: safelane/experiment/variants.hpp), and per episode the metrics of the risk index and
// the surrogate safety measures, the prediction error along the episode and the MPC's timing.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>


#include "safelane/sim/episode.hpp"
#include "safelane/sim/mpc_controller.hpp"
#include "safelane/sim/oracle_predictor.hpp"
#include "safelane/traffic/scenario.hpp"
#include "safelane/core/fields.hpp"
#include "safelane/experiment/variants.hpp"

namespace safelane {

struct ComparisonOptions {
  /// Which trained networks the "lstm" and "nio" variants load: "sim" (trained on the traffic
  /// simulation's data set: lstm-sim, nio-sim) or "ngsim" (lstm-ngsim, nio-ngsim).
  std::string models = "sim";
  MpcControllerOptions controller;
  EpisodeOptions episode;
  double lane_centre_tolerance_m = 0.3;  ///< lane change complete when within this of the target centre
  /// The "oracle" variant's predictor (OracleOptions::events_known_before_onset false: the
  /// oracle that learns of a scripted event at its onset, docs/closed-loop.md, "Jerk").
  OracleOptions oracle;
  void Validate(const std::string& prefix = "comparison") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("models", s.models);
    v("controller", s.controller);
    v("episode", s.episode);
    v("lane_centre_tolerance_m", s.lane_centre_tolerance_m);
    v("oracle", s.oracle);
  }
};

/// One row per control step: the ego and the metrics at that instant.
struct StepRecord {
  double t_s = 0.0;
  VehicleState ego;
  ControlInput command;
  int lane = 0;
  double rai_gap_actual = 0.0;
  double rai_field_actual = 0.0;
  double rai_gap_predicted = 0.0;   ///< max over the MPC horizon (planned ego vs predicted obstacles)
  double rai_field_predicted = 0.0;
  int relevant_id = -1;             ///< the ego's leader (nearest ahead in the lanes it occupies)
  double gap_m = std::numeric_limits<double>::quiet_NaN();
  double ttc_s = std::numeric_limits<double>::infinity();
  double solve_ms = 0.0;
  int iterations = 0;
  int attempts = 0;        ///< Ipopt runs of the solve (a failed primal-dual warm start is retried)
  std::string last_start;  ///< how the last attempt started: primal-dual, primal or cold
  int obstacles_in_nlp = 0;   ///< predicted vehicles with keep-out constraints in the solve
  int obstacles_omitted = 0;  ///< predicted vehicles whose constraints could not bind (left out)
  int followers_ignored = 0;  ///< MpcStepLog::followers_ignored: vehicles behind in the kept lane, not given to the MPC
  std::string mpc_status;
  std::string fallback;
  std::string decision;
  std::string decision_rule;  ///< MpcStepLog::decision_rule: which rule changed the decision at this step
  double thw_s = std::numeric_limits<double>::infinity();  ///< time headway to the relevant vehicle
  double drac_mps2 = 0.0;     ///< deceleration rate to avoid the crash behind the relevant vehicle
  double prediction_ade_m = std::numeric_limits<double>::quiet_NaN();  ///< this step's forecast against what happened
  double reference_speed_mps = std::numeric_limits<double>::quiet_NaN();  ///< the MPC reference's speed (car following)
};

struct EpisodeMetrics {
  bool collision = false;
  double max_rai_gap = 0.0, mean_rai_gap = 0.0;
  double max_rai_field = 0.0, mean_rai_field = 0.0;
  double max_rai_gap_predicted = 0.0, mean_rai_gap_predicted = 0.0;
  double min_gap_m = std::numeric_limits<double>::infinity();
  double min_ttc_s = std::numeric_limits<double>::infinity();
  double max_decel_mps2 = 0.0;
  double rms_jerk_mps3 = 0.0;
  /// From the target-lane request to the start of the final stay in the target lane, within
  /// lane_centre_tolerance_m of its centre; NaN when no change was needed or it did not end
  /// there (lane_change_outcome says which).
  double lane_change_completion_s = std::numeric_limits<double>::quiet_NaN();
  bool lane_change_needed = false;     ///< the scenario's target lane differs from the start lane
  bool lane_change_completed = false;  ///< finite lane_change_completion_s
  /// Trackability of the planner's reference: the RMS and the largest |y - y_ref| of the ego's
  /// centre against the lane change's reference over the steps a change was driven (either
  /// planner; MpcStepLog::reference_y_m); NaN without a change.
  double lane_change_tracking_rms_m = std::numeric_limits<double>::quiet_NaN();
  double lane_change_tracking_max_m = std::numeric_limits<double>::quiet_NaN();
  /// Entries of the ego's centre into the target lane that were followed by a return out of it.
  int lane_change_reversals = 0;
  /// "not-needed", "completed", "reversed" (back out of the target lane and not in it at the
  /// end), "aborted" (changes started and given up before the marking), "not-started" (the
  /// planner never found a gap), "unfinished" (in the target lane at the end but not yet within
  /// the centre tolerance, or still changing).
  std::string lane_change_outcome = "not-needed";
  double min_thw_s = std::numeric_limits<double>::infinity();  ///< time headway to the relevant vehicle
  double max_drac_mps2 = 0.0;          ///< deceleration rate to avoid a crash (Cooper & Ferguson 1976)
  /// Efficiency: the episode's duration less the time the distance driven takes at the desired
  /// speed (0 for a car that drove at its desired speed throughout; more for slower driving).
  double time_lost_s = 0.0;
  double distance_m = 0.0;             ///< along the road (x) over the episode
  /// The ego's braking onset after its leader's scripted brake event: the first command at or
  /// below -kBrakingOnsetDecel_mps2 at or after the event, less the event's time; NaN when no
  /// leader brakes by script or the ego never brakes that hard. Negative: it braked before.
  double braking_onset_delay_s = std::numeric_limits<double>::quiet_NaN();
  /// Chatter of the acceleration command: sign changes of its first difference per second
  /// (differences below kChatterDeadband_mps3 count as no change) and the RMS of its second
  /// difference a_{k+1} - 2 a_k + a_{k-1}.
  double jerk_sign_changes_per_s = 0.0;
  double accel_second_difference_rms_mps2 = 0.0;
  double mean_speed_mps = 0.0;
  double prediction_ade_m = std::numeric_limits<double>::quiet_NaN();  ///< mean over steps and vehicles, over the MPC horizon
  double prediction_fde_m = std::numeric_limits<double>::quiet_NaN();  ///< at the horizon's end
  double solve_ms_median = 0.0, solve_ms_p99 = 0.0, solve_ms_max = 0.0;
  /// Deadline accounting (timing figures: they change with the machine's speed): the 99.9th
  /// percentile of the steps' solve times, and the steps whose solve took more than half of
  /// and more than the whole control period (a real car would have missed the latter).
  double solve_ms_p999 = 0.0;
  int steps_over_half_period = 0;
  int steps_over_period = 0;
  double iterations_median = 0.0;
  /// The hardest step: the most Ipopt iterations of a step and the step's time (the first such
  /// step; machine-independent), and the time of the step with the longest solve (timing).
  int iterations_max = 0;
  double iterations_max_t_s = std::numeric_limits<double>::quiet_NaN();
  double slowest_step_t_s = std::numeric_limits<double>::quiet_NaN();
  int fallbacks = 0;          ///< steps whose input came from a fallback
  int unsolved = 0;           ///< steps whose solve did not converge (fallback or not)
  int lane_change_aborts = 0;
  /// What went wrong during the episode (docs/reliability.md): EpisodeResult::termination,
  /// the number of steps of each unsolved MPC status (ToString(MpcStatus): "iteration_limit",
  /// "time_limit", "numerical_error", ...), of each fallback, and of steps whose prediction had
  /// to be replaced (non-finite or absurd tracks).
  std::string termination = "completed";
  std::map<std::string, int> mpc_faults;
  std::map<std::string, int> fallback_kinds;
  int prediction_fault_steps = 0;
  bool left_road = false;
  double wall_s = 0.0;
  double realtime_factor = 0.0;  ///< simulated seconds per wall second
};

/// Braking counts as begun at this command (EpisodeMetrics::braking_onset_delay_s): beyond the
/// +-0.5 m/s^2 of car following and speed keeping, below the 2-3 m/s^2 of a firm stop.
constexpr double kBrakingOnsetDecel_mps2 = 1.0;
/// A jerk below this is no change of direction (EpisodeMetrics::jerk_sign_changes_per_s): the
/// solver's tolerance moves a held command by ~1e-4 m/s^2 a step, i.e. 1e-3 m/s^3.
constexpr double kChatterDeadband_mps3 = 0.01;

struct VariantRun {
  std::string variant;
  std::string predictor;
  VariantSpec spec;  ///< what ran: kind, model file and its SHA-256
  EpisodeResult episode;
  std::vector<StepRecord> steps;
  EpisodeMetrics metrics;
  /// The controller's record of every step: the forecasts it planned against and its plan
  /// (forecasts.csv and plan.csv of WriteVariantOutputs).
  std::vector<MpcStepLog> log;
};

/// The predictor of a variant spec (ParseVariantSpec with `models`): the oracle needs the
/// episode's world and so is made at its first step, with `oracle`.
MpcController::PredictorFactory VariantPredictorFactory(const std::string& variant, const std::string& models,
                                                        const OracleOptions& oracle = {});
/// The predictor's name of a variant spec: "lstm-sim" for "lstm" with models "sim", the model's
/// name for NAME=MODEL_FILE, else the variant's name. Throws InvalidParameter("variant") if unknown.
std::string VariantPredictorName(const std::string& variant, const std::string& models);

/// An episode's per-step records and metrics, from what the episode recorded (RunEpisode with
/// record = true) and the MPC's log of every step: the metric phase of RunVariant, for a
/// program that runs its own controller. `lane_change_aborts`: MpcController::aborts().
struct MeasuredEpisode {
  std::vector<StepRecord> steps;
  EpisodeMetrics metrics;
};
MeasuredEpisode MeasureEpisode(const Scenario& scenario, const EpisodeResult& episode, const std::vector<MpcStepLog>& log,
                               int lane_change_aborts, const ComparisonOptions& options = {});

/// Runs one episode of `scenario` with the variant's MPC; `variant` is a spec (ParseVariantSpec:
/// "lstm", "mine=out/my-lstm.json", a registered name).
VariantRun RunVariant(const Scenario& scenario, const std::string& variant, const ComparisonOptions& options = {});
/// The same with a parsed spec (no file is checked again).
VariantRun RunVariant(const Scenario& scenario, const VariantSpec& variant, const ComparisonOptions& options = {});


/// forecasts.csv: one row per control step, vehicle and horizon point:
/// t_s (when the forecast was made), id, t_forecast_s, x_m, y_m, heading_rad, speed_mps.
void WriteForecastsCsv(const std::string& path, const std::vector<MpcStepLog>& log);
/// plan.csv: one row per control step and stage k = 0..N: t_s, k, t_plan_s, the planned state
/// (x_m, y_m, heading_rad, vx_mps, vy_mps, yaw_rate_radps) and the input applied from that stage
/// (steering_rad, accel_mps2; empty at k = N), and the step's mpc_status and fallback.
void WritePlanCsv(const std::string& path, const std::vector<MpcStepLog>& log);
/// timeseries.csv (StepRecord per row), agents.csv (every vehicle, WriteEpisodeCsv),
/// forecasts.csv and plan.csv (per control step, the forecast of every vehicle the MPC saw and
/// its planned ego trajectory; WriteForecastsCsv, WritePlanCsv) and summary.json (metrics,
/// episode summary, provenance) into `dir` (created). docs/data-formats.md describes the files.
void WriteVariantOutputs(const std::string& dir, const Scenario& scenario, const VariantRun& run,
                         const ComparisonOptions& options);

}  // namespace safelane
