#pragma once
// Evaluation of any Predictor on a Dataset split, through the Predictor interface
// (docs/prediction.md, "Evaluation"):
//  - trajectories: every window with a full history and future; RMSE at each horizon
//    h = sqrt(mean over samples of (dx^2 + dy^2)) (CS-LSTM's metric), ADE (mean Euclidean error
//    over the 25 future steps), FDE (mean Euclidean error at 5 s);
//  - intention (predictors with has_intention()): for each lead time L, one sample per lane
//    change, the last 5 Hz sample at or before (crossing time - L), plus every lane-keeping
//    sample with no crossing within keep_margin_s before or after it; predicted class =
//    the most probable of keep/left/right; accuracy, precision and recall of left and right.
//  - the interacting subset (EvaluationOptions::interacting_only, InteractingWindow below): the
//    trajectory windows in which another vehicle changes lanes into the target's lane ahead of it
//    within the forecast horizon.
// A predictor that uses_neighbours() is given scenes of one frame each (the windows of that
// frame and every other vehicle of the data observed at it), the others batches of windows.
#include <functional>
#include <string>
#include <vector>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/neighbour_grid.hpp"
#include "safelane/prediction/predictor.hpp"

namespace safelane {

/// One trajectory window of an evaluation and the predictor's answer for it, as the metrics
/// see it (docs/prediction.md, "Window forecasts"): the network input features of its history
/// (HistoryFeatures of the window's samples, as the network predictors compute them), the
/// present state, and the true and predicted future positions relative to the present.
struct WindowForecast {
  int vehicle_id = 0;
  long frame = 0;                  ///< Frame_ID of the present sample
  Split split = Split::kTrain;
  TrajectoryPoint present;         ///< the present state; t_s = 0
  std::vector<float> features;     ///< history_steps x kFeatureCount, step-major, oldest step first
  std::vector<double> truth_m;     ///< future_steps x 2: (x_k - x_0, y_k - y_0), k = 1 .. future_steps
  std::vector<double> forecast_m;  ///< the same for the predicted positions at t_k = k * sample period
};

struct EvaluationOptions {
  std::vector<double> horizons_s = {1, 2, 3, 4, 5};
  std::vector<double> lead_times_s = {1, 2, 3};
  double keep_margin_s = 4.0;  ///< lane-keeping samples: no crossing within this time (the issue's 4 s)
  int batch_agents = 512;      ///< agents per PredictionScene (one batched network pass)
  /// Shard `shard_index` of `shard_count`: only the tracks with vehicle_id mod count == index
  /// (every window and lane change of a track stays in one shard). 0 of 1 = everything.
  int shard_index = 0;
  int shard_count = 1;
  /// Only the interacting windows (InteractingWindow) count in the trajectory metrics.
  bool interacting_only = false;
  /// How far ahead a vehicle changing into the target's lane counts (InteractingWindow): the
  /// neighbour grid's leader range by default.
  double interacting_ahead_m = NeighbourGridOptions{}.ahead_m;
  /// When set, called for every trajectory window the metrics use, in their order (the
  /// `evaluate --forecasts` export).
  std::function<void(const WindowForecast&)> on_window;
};

/// What an evaluation adds up: sums over samples, which add exactly over disjoint sets of
/// tracks, so shards of one evaluation merge into the unsharded result (up to the order of the
/// floating-point additions). Metrics are computed from them by FinishEvaluation.
struct EvaluationSums {
  long samples = 0;
  std::vector<double> squared_error_m2;  ///< per future step: sum over samples of dx^2 + dy^2
  double ade_sum_m = 0, fde_sum_m = 0;
  bool has_intention = false;
  long keep_samples = 0, keep_as_left = 0, keep_as_right = 0;  ///< lane-keeping samples and how they were classified
  struct Lead {
    double lead_time_s = 0;
    long left_changes = 0, right_changes = 0;
    long changes_as_left = 0, changes_as_right = 0;  ///< lane changes predicted left / right
    long true_left = 0, true_right = 0;              ///< lane changes predicted correctly
  };
  std::vector<Lead> leads;
  /// Adds another shard's sums (same options and data); throws std::invalid_argument on a mismatch.
  EvaluationSums& operator+=(const EvaluationSums& other);
};

struct IntentionMetrics {
  double lead_time_s = 0;
  long samples = 0, left_changes = 0, right_changes = 0, keep_samples = 0;
  double accuracy = 0, precision_left = 0, recall_left = 0, precision_right = 0, recall_right = 0;
};

struct EvaluationResult {
  std::string model, split;
  long samples = 0;
  std::vector<double> horizons_s, rmse_m;
  double ade_m = 0, fde_m = 0;
  bool has_intention = false;
  std::vector<IntentionMetrics> intention;
  double seconds = 0;  ///< wall time of the evaluation
  EvaluationSums sums; ///< what the metrics were computed from (for merging shards)
};

/// Whether window `window` (with a full future) is interacting: some other track observed at
/// the window's present frame (FrameIndex) has a lane change (ProcessedTrack::changes, the
/// protocol's dwell rule) whose first frame in the new lane lies within (present, present +
/// future_steps periods], and at the first 5 Hz sample at or after that frame the changer is in
/// the target's lane (Highway::LaneAt of both lateral positions, protocol.highway) with
/// 0 < x_changer - x_target <= ahead_m. A changer whose track ends before that sample does not count.
bool InteractingWindow(const Dataset& data, const FrameIndex& index, int window, double ahead_m);

/// split: 0 train, 1 validation, 2 test, -1 all.
EvaluationResult Evaluate(const Predictor& predictor, const Dataset& data, int split, const EvaluationOptions& options = {});
/// The metrics of `sums` (RMSE at `horizons_s` on the data's 5 Hz grid of `sample_period_s`).
EvaluationResult FinishEvaluation(const EvaluationSums& sums, const std::vector<double>& horizons_s, double sample_period_s);

/// The result as JSON text: model, split, samples, horizons_s, rmse_m, ade_m, fde_m and, with
/// intention, intention.{lead_times_s, accuracy, precision_left, recall_left, precision_right,
/// recall_right, samples, left_changes, right_changes, keep_samples} (arrays over the lead times).
std::string EvaluationToJsonText(const EvaluationResult& r);
/// The --forecasts CSV (docs/prediction.md, "Window forecasts"): the header line
/// vehicle_id,frame,split,x_m,y_m,heading_rad,speed_mps,accel_mps2, then f{k}_{feature} for the
/// history steps k = 0 (oldest) .. history_steps - 1 (the present) and FeatureNames(), then
/// true_dx{k}_m,true_dy{k}_m and pred_dx{k}_m,pred_dy{k}_m for k = 1 .. future_steps.
std::string WindowForecastCsvHeader(int history_steps, int future_steps);
/// Appends one row: the state with 17 significant digits (exact), features (floats) and
/// offsets with 9 (float-exact; offsets below 1 km to 5e-7 m).
void AppendWindowForecastCsv(const WindowForecast& f, std::string& out);
/// The result as a Markdown table.
std::string FormatEvaluationTable(const EvaluationResult& r);

}  // namespace safelane
