#pragma once
// Risk assessment index (RAI), the project's definition (docs/safety.md; METHODS.md sec. 2, a
// proposal: the formula of the paper the project starts from is not available).
//
//   RAI_gap(t)   = max_i clip(1 - g_i(t) / (D_i(t) - (L_e + L_i)/2), 0, 1)  over obstacles i that
//                  overlap the ego laterally, |dy_i| < (W_e + W_i)/2 + margin; g_i the bumper-to-
//                  bumper longitudinal gap, D_i the centre-to-centre safe distance of a
//                  SafeDistanceModel (Gipps by default) for the pair in its actual order.
//                  0 = every gap at or beyond the safe distance, 1 = contact (or overlap).
//   RAI_field(t) = sum_i A exp(-ds_i^2 / (2 sigma_s,i^2) - dd_i^2 / (2 sigma_d,i^2)),
//                  sigma_s,i = sigma_s0 + kappa * max(0, closing speed), sigma_d = (W_i + W_e)/2.
//
// Computed (a) over a planned horizon against predicted obstacle trajectories (what the planner
// believes) and (b) along an actual trajectory against the actual ones (what happened).
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "safelane/core/geometry.hpp"
#include "safelane/core/trajectory.hpp"
#include "safelane/safety/safe_distance_model.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

struct RaiParameters {
  double lateral_margin_m = 0.0;   ///< added to (W_e + W_i)/2 in the lateral-overlap test (project choice)
  double field_amplitude = 1.0;    ///< A (project choice: dimensionless, 1 at the obstacle's centre)
  double field_sigma_s0_m = 0.0;   ///< sigma_s0; <= 0 means L_i + L_e (METHODS.md sec. 2 default)
  double field_kappa_s = 1.0;      ///< kappa: growth of sigma_s with closing speed (METHODS.md sec. 2)
  double field_sigma_d_m = 0.0;    ///< sigma_d; <= 0 means (W_i + W_e)/2 (METHODS.md sec. 2 default)
  void Validate(const std::string& prefix = "rai") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("lateral_margin_m", s.lateral_margin_m);
    v("field_amplitude", s.field_amplitude);
    v("field_sigma_s0_m", s.field_sigma_s0_m);
    v("field_kappa_s", s.field_kappa_s);
    v("field_sigma_d_m", s.field_sigma_d_m);
  }
};

/// RAI_gap of the ego against one obstacle at one instant (0 when they do not overlap laterally).
double RaiGap(const TrajectoryPoint& ego, const VehicleGeometry& ego_geometry, const TrajectoryPoint& obstacle,
              const VehicleGeometry& obstacle_geometry, const SafeDistanceModel& model, const RaiParameters& params);
/// One obstacle's term of RAI_field at one instant.
double RaiFieldTerm(const TrajectoryPoint& ego, const VehicleGeometry& ego_geometry, const TrajectoryPoint& obstacle,
                    const VehicleGeometry& obstacle_geometry, const RaiParameters& params);

struct RiskSample {
  double t_s = 0.0;
  double rai_gap = 0.0;      ///< max over obstacles
  double rai_field = 0.0;    ///< sum over obstacles
  int worst_obstacle_id = -1;  ///< the obstacle giving rai_gap (-1 when rai_gap = 0)
};

struct RiskSummary {
  std::vector<RiskSample> samples;
  double max_rai_gap = 0.0;
  double max_rai_gap_time_s = std::numeric_limits<double>::quiet_NaN();
  double max_rai_field = 0.0;
  double max_rai_field_time_s = std::numeric_limits<double>::quiet_NaN();
  double mean_rai_gap = 0.0;
  double mean_rai_field = 0.0;
};

/// Risk of the ego at time t against every obstacle (each sampled at t).
RiskSample RiskAt(double t_s, const TrajectoryPoint& ego, const VehicleGeometry& ego_geometry,
                  const std::vector<VehicleTrack>& obstacles, const SafeDistanceModel& model,
                  const RaiParameters& params = {});

/// (b) Along an actual trajectory: RAI at each of `times_s` from the ego's and the obstacles'
/// actual trajectories.
RiskSummary RiskAlongTrajectory(const Trajectory& ego, const VehicleGeometry& ego_geometry,
                                const std::vector<VehicleTrack>& obstacles, const std::vector<double>& times_s,
                                const SafeDistanceModel& model, const RaiParameters& params = {});

/// (a) Over a predicted horizon: the ego's planned trajectory against the obstacles' predicted
/// trajectories (from any Predictor) at the horizon times. The same computation as (b) on
/// different inputs; max_rai_gap is then "the worst risk the planner expects".
inline RiskSummary PredictedRisk(const Trajectory& ego_plan, const VehicleGeometry& ego_geometry,
                                 const std::vector<VehicleTrack>& predicted_obstacles,
                                 const std::vector<double>& horizon_times_s, const SafeDistanceModel& model,
                                 const RaiParameters& params = {}) {
  return RiskAlongTrajectory(ego_plan, ego_geometry, predicted_obstacles, horizon_times_s, model, params);
}

}  // namespace safelane
