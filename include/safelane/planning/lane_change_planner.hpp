#pragma once
// Lane-change tuning with NLopt (docs/planning.md). Decision variables: the duration T of the
// cubic (its length x_f follows from the speed profile) and the delay t_d before it starts (when
// the gap is not yet open). Minimises
//   J = w_a int y_tt^2 dt + w_j int y_ttt^2 dt + w_t (t_d + T) + w_x (x(t_0 + t_d + T) - x_0)
// (integrals over the manoeuvre, comfort; time and distance to complete, efficiency) subject to
//   |y_tt| <= a_y,max at the check points of the manoeuvre (comfort limit),
//   Gipps (or any SafeDistanceModel) distances plus a buffer to the current-lane leader over
//   [t_0, t_e] and to every target-lane vehicle (lead or lag, by its actual order) over [t_s, t_e],
//   evaluated on their predicted trajectories (from any Predictor).
// The ego's longitudinal motion is the request's speed with a constant planned acceleration.
// A grid over the search window finds a safe starting point (or proves, at the grid's resolution,
// that none exists: the gap is rejected); then NLopt refines it with exact gradients (SLSQP) or
// without (COBYLA), and a dense check of the final plan confirms it is safe between the samples.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "safelane/core/geometry.hpp"
#include "safelane/core/highway.hpp"
#include "safelane/core/trajectory.hpp"
#include "safelane/planning/lane_change_path.hpp"
#include "safelane/safety/safe_distance_model.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

enum class LaneChangeAlgorithm {
  kGradientSlsqp,        ///< NLopt LD_SLSQP with exact gradients (AutoDiff)
  kDerivativeFreeCobyla, ///< NLopt LN_COBYLA
};
const char* ToString(LaneChangeAlgorithm a);

/// Cost weights (the project's choice, docs/planning.md). For a change of 3.75 m at constant speed
/// they give a duration of 5.14 s (4.74 s without the jerk term).
struct LaneChangeCostWeights {
  double lateral_accel_s3pm2 = 1.0;  ///< w_a on int y_tt^2 dt [m^2/s^3]
  double lateral_jerk_s5pm2 = 0.5;   ///< w_j on int y_ttt^2 dt [m^2/s^5]
  double time_1ps = 1.0;             ///< w_t on the time to complete [s]
  double distance_1pm = 0.0;         ///< w_x on the distance to complete [m]
  void Validate(const std::string& prefix = "weights") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("lateral_accel_s3pm2", s.lateral_accel_s3pm2);
    v("lateral_jerk_s5pm2", s.lateral_jerk_s5pm2);
    v("time_1ps", s.time_1ps);
    v("distance_1pm", s.distance_1pm);
  }
};

struct LaneChangePlannerParameters {
  LaneChangeCostWeights weights;
  double max_lateral_accel_mps2 = 2.0;  ///< a_y,max on y_tt (project choice, well below the 0.3-0.4 g comfort bound of METHODS.md sec. 4)
  double min_duration_s = 2.0;          ///< search window for T
  double max_duration_s = 10.0;
  double max_start_delay_s = 4.0;       ///< search window for t_d; 0 = start now or never
  double safety_buffer_m = 0.5;         ///< added to the safe distance in the optimiser (covers the gaps between check points)
  int constraint_samples = 24;          ///< check points per window (M + 1 points, ends included)
  int grid_durations = 17;              ///< grid points in T for the start point and rejection
  int grid_delays = 9;                  ///< grid points in t_d (1 when max_start_delay_s = 0)
  double relevance_range_m = 200.0;     ///< obstacles farther away (along x, at t_0) are ignored
  LaneChangeAlgorithm algorithm = LaneChangeAlgorithm::kGradientSlsqp;
  double xtol_rel = 1e-10;              ///< NLopt stopping test on the variables
  int max_evaluations = 500;            ///< NLopt budget
  double verification_step_s = 0.05;   ///< dense check of the final plan (no buffer)
  void Validate(const std::string& prefix = "planner") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("weights", s.weights);
    v("max_lateral_accel_mps2", s.max_lateral_accel_mps2);
    v("min_duration_s", s.min_duration_s);
    v("max_duration_s", s.max_duration_s);
    v("max_start_delay_s", s.max_start_delay_s);
    v("safety_buffer_m", s.safety_buffer_m);
    v("constraint_samples", s.constraint_samples);
    v("grid_durations", s.grid_durations);
    v("grid_delays", s.grid_delays);
    v("relevance_range_m", s.relevance_range_m);
    v.Enum("algorithm", s.algorithm,
           FieldEnumNames<LaneChangeAlgorithm>{{"slsqp", LaneChangeAlgorithm::kGradientSlsqp},
                                          {"cobyla", LaneChangeAlgorithm::kDerivativeFreeCobyla}});
    v("xtol_rel", s.xtol_rel);
    v("max_evaluations", s.max_evaluations);
    v("verification_step_s", s.verification_step_s);
  }
};

struct LaneChangeRequest {
  TrajectoryPoint ego;               ///< present state (t, x, y, heading = theta, speed)
  VehicleGeometry ego_geometry;
  int source_lane = 2;               ///< lane the ego is leaving (its leader there is constrained)
  int target_lane = 3;
  double planned_accel_mps2 = 0.0;   ///< ego's constant longitudinal acceleration during the manoeuvre
};

enum class LaneChangePlanStatus {
  kOptimal,             ///< NLopt converged to a safe optimum
  kFeasibleNotOptimal,  ///< NLopt did not converge; the best safe grid point is returned
  kGapRejected,         ///< no safe change inside the search window: no plan
  kInvalidRequest,      ///< e.g. the ego would stop within the window, or an unknown lane
};
const char* ToString(LaneChangePlanStatus s);

struct LaneChangePlan {
  LaneChangePlanStatus status = LaneChangePlanStatus::kGapRejected;
  std::string message;
  std::string algorithm;
  double start_delay_s = 0.0;           ///< t_d
  double duration_s = 0.0;              ///< T
  double length_m = 0.0;                ///< x_f
  double lateral_offset_m = 0.0;        ///< y_f
  double start_time_s = 0.0;            ///< t_s = t_0 + t_d (absolute)
  double end_time_s = 0.0;              ///< t_e = t_s + T
  double cost = 0.0;
  double peak_lateral_accel_mps2 = 0.0; ///< on the dense check
  double min_safety_margin_m = 0.0;     ///< smallest (gap - safe distance) on the dense check, centre based
  int critical_obstacle_id = -1;        ///< where that margin is
  int current_lane_leader_id = -1;      ///< roles at t_0 (-1 = none)
  int target_lead_id = -1;
  int target_lag_id = -1;
  int evaluations = 0;                  ///< NLopt objective evaluations
  double solve_time_s = 0.0;            ///< wall time of Plan()
  std::optional<LaneChangeReference> reference;  ///< present when accepted()
  bool accepted() const noexcept {
    return status == LaneChangePlanStatus::kOptimal || status == LaneChangePlanStatus::kFeasibleNotOptimal;
  }
};

class LaneChangePlanner {
 public:
  /// Validates the parameters; the model defaults to Gipps with default parameters.
  explicit LaneChangePlanner(const LaneChangePlannerParameters& params = {},
                             std::shared_ptr<const SafeDistanceModel> model = DefaultSafeDistanceModel(),
                             const Highway& highway = Highway());

  /// Plans from the request's state against the predicted obstacles. Never throws for solver
  /// trouble (that is a status); throws InvalidParameter for a malformed request (bad geometry,
  /// non-finite state).
  LaneChangePlan Plan(const LaneChangeRequest& request, const std::vector<VehicleTrack>& predicted) const;

  const LaneChangePlannerParameters& parameters() const noexcept { return params_; }
  const SafeDistanceModel& safe_distance_model() const noexcept { return *model_; }
  const Highway& highway() const noexcept { return highway_; }

 private:
  LaneChangePlannerParameters params_;
  std::shared_ptr<const SafeDistanceModel> model_;
  Highway highway_;
};

}  // namespace safelane
