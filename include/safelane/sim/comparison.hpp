#pragma once
// The paper's comparison (docs/closed-loop.md): one scenario, the same MPC, four predictors
// (variants "lstm", "nio", "cv", "oracle"), and per episode the metrics of the risk index and
// the surrogate safety measures, the prediction error along the episode and the MPC's timing.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "safelane/sim/episode.hpp"
#include "safelane/sim/mpc_controller.hpp"
#include "safelane/sim/scenario.hpp"

namespace safelane {

/// The variants, in table order.
const std::vector<std::string>& VariantNames();

struct ComparisonOptions {
  /// Which trained networks the "lstm" and "nio" variants load: "sim" (trained on the traffic
  /// simulation's data set: lstm-sim, nio-sim) or "ngsim" (lstm-ngsim, nio-ngsim).
  std::string models = "sim";
  MpcControllerOptions controller;
  EpisodeOptions episode;
  double lane_centre_tolerance_m = 0.3;  ///< lane change complete when within this of the target centre
  void Validate(const std::string& prefix = "comparison") const;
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
  std::string mpc_status;
  std::string fallback;
  std::string decision;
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
  double lane_change_completion_s = std::numeric_limits<double>::quiet_NaN();  ///< from the target-lane request; NaN: none needed or not done
  double mean_speed_mps = 0.0;
  double prediction_ade_m = std::numeric_limits<double>::quiet_NaN();  ///< mean over steps and vehicles, over the MPC horizon
  double prediction_fde_m = std::numeric_limits<double>::quiet_NaN();  ///< at the horizon's end
  double solve_ms_median = 0.0, solve_ms_p99 = 0.0, solve_ms_max = 0.0;
  double iterations_median = 0.0;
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

struct VariantRun {
  std::string variant;
  std::string predictor;
  EpisodeResult episode;
  std::vector<StepRecord> steps;
  EpisodeMetrics metrics;
};

/// The predictor of a variant ("lstm", "nio", "cv", "oracle"); the oracle needs the episode's
/// world and so is made at its first step.
MpcController::PredictorFactory VariantPredictorFactory(const std::string& variant, const std::string& models);
std::string VariantPredictorName(const std::string& variant, const std::string& models);

/// Runs one episode of `scenario` with the variant's MPC.
VariantRun RunVariant(const Scenario& scenario, const std::string& variant, const ComparisonOptions& options = {});

nlohmann::json MetricsJson(const EpisodeMetrics& m);
/// timeseries.csv (StepRecord per row), agents.csv (every vehicle, WriteEpisodeCsv) and
/// summary.json (metrics, episode summary, provenance) into `dir` (created).
void WriteVariantOutputs(const std::string& dir, const Scenario& scenario, const VariantRun& run,
                         const ComparisonOptions& options);

}  // namespace safelane
