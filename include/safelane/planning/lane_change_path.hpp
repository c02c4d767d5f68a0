#pragma once
// The cubic lane-change path of the paper (Sun et al., eq. 2; docs/planning.md):
//   y(x) = tan(theta) x + (3 y_f - 2 x_f tan(theta)) / x_f^2 x^2 + (x_f tan(theta) - 2 y_f) / x_f^3 x^3,
// with y(0) = 0, y'(0) = tan(theta), y(x_f) = y_f, y'(x_f) = 0, x measured from the start of the
// planned step and theta the heading there, so a change can be re-planned from any point of an
// ongoing one. Along a longitudinal motion x(t) the road-frame lateral acceleration and jerk are
//   y_tt = y'' x_t^2 + y' x_tt,   y_ttt = y''' x_t^3 + 3 y'' x_t x_tt + y' x_ttt.
// LaneChangeReference turns a path and a constant-acceleration speed profile into the
// time-parametrised reference (x(t), y(t), psi(t), speed, curvature) that the MPC tracks.
#include <cmath>
#include <string>
#include <vector>

#include "safelane/core/trajectory.hpp"

namespace safelane {

/// Coefficients a1, a2, a3 of y = a1 x + a2 x^2 + a3 x^3 (eq. 2), templated for exact derivatives
/// with respect to the length x_f and the offset y_f.
template <typename T>
struct CubicCoefficients {
  T a1, a2, a3;
};
template <typename T>
CubicCoefficients<T> CubicLaneChangeCoefficients(const T& tan_theta, const T& length_m, const T& offset_m) {
  const T xf2 = length_m * length_m;
  return {tan_theta, (3.0 * offset_m - 2.0 * length_m * tan_theta) / xf2,
          (length_m * tan_theta - 2.0 * offset_m) / (xf2 * length_m)};
}

class CubicLaneChangePath {
 public:
  /// Throws InvalidParameter unless |theta| <= 1.4 rad, x_f > 0 and everything finite.
  CubicLaneChangePath(double start_heading_rad, double length_m, double lateral_offset_m);
  /// Re-planning from a point of an ongoing change: theta is the current heading, the offset the
  /// rest of the way to `target_y_m`, the length what remains.
  static CubicLaneChangePath Replan(double current_heading_rad, double current_y_m, double target_y_m,
                                    double remaining_length_m) {
    return CubicLaneChangePath(current_heading_rad, remaining_length_m, target_y_m - current_y_m);
  }

  double start_heading_rad() const noexcept { return theta_; }
  double length_m() const noexcept { return xf_; }
  double lateral_offset_m() const noexcept { return yf_; }
  const CubicCoefficients<double>& coefficients() const noexcept { return c_; }

  // Local coordinates: x from the start of the step. On [0, x_f] the cubic; before 0 the straight
  // line along theta; after x_f the straight line y = y_f (heading 0).
  double Y(double x) const;
  double Slope(double x) const;             ///< y'
  double SecondDerivative(double x) const;  ///< y''
  double ThirdDerivative(double x) const;   ///< y''' (6 a3 on the cubic)
  double Heading(double x) const { return std::atan(Slope(x)); }
  double Curvature(double x) const;  ///< kappa = y'' / (1 + y'^2)^(3/2), 1/m, positive to the left
  /// Road-frame lateral acceleration y_tt at x for longitudinal speed x_t and acceleration x_tt.
  double LateralAcceleration(double x, double speed_x_mps, double accel_x_mps2) const;
  /// Lateral jerk y_ttt at x (x_ttt = 0: constant longitudinal acceleration).
  double LateralJerk(double x, double speed_x_mps, double accel_x_mps2) const;
  /// max |y''| on [0, x_f]: y'' is linear in x, so it is at an end point.
  double MaxAbsSecondDerivative() const;

 private:
  double theta_, xf_, yf_;
  CubicCoefficients<double> c_;
};

/// One sample of the reference.
struct ReferencePoint {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;          ///< psi_ref = theta before the change, atan(y') on it (no sideslip)
  double speed_mps = 0.0;            ///< speed along the path, x_t sqrt(1 + y'^2)
  double longitudinal_speed_mps = 0.0;  ///< x_t
  double curvature_1pm = 0.0;        ///< kappa of the path
  double lateral_accel_mps2 = 0.0;   ///< y_tt
  double lateral_jerk_mps3 = 0.0;    ///< y_ttt
};

/// A lane change as the decision layer and the MPC drive it: the reference along it and when its
/// lateral motion ends. The cubic planner's (LaneChangeReference, below) and the learned
/// planner's (LearnedLaneChangeReference, planning/learned_plan_correction.hpp).
class LaneChangeManoeuvre {
 public:
  virtual ~LaneChangeManoeuvre() = default;
  virtual ReferencePoint Sample(double t_s) const = 0;
  /// When the lateral motion ends (infinity if the vehicle stops before).
  virtual double lane_change_end_time_s() const = 0;
};

/// Longitudinal motion x(t) = x0 + v0 (t - t0) + a (t - t0)^2 / 2 (standing still once the speed
/// reaches 0 when a < 0); before `lane_change_start_time_s` the straight line from (x0, y0) along
/// `start_heading_rad`, then the cubic from where that line is at the start time. Sample() is a
/// handful of flops and allocates nothing: cheap enough for an MPC at any rate.
class LaneChangeReference : public LaneChangeManoeuvre {
 public:
  LaneChangeReference(double t0_s, double x0_m, double y0_m, double speed0_mps, double accel_mps2,
                      double lane_change_start_time_s, const CubicLaneChangePath& path);

  ReferencePoint Sample(double t_s) const override;
  std::vector<ReferencePoint> Sample(const std::vector<double>& times_s) const;
  /// The reference as a Trajectory (speed along the path), for the risk and collision checks.
  Trajectory ToTrajectory(const std::vector<double>& times_s) const;

  double start_time_s() const noexcept { return t0_; }
  double lane_change_start_time_s() const noexcept { return ts_; }
  /// When x reaches the end of the cubic (infinity if the vehicle stops before).
  double lane_change_end_time_s() const noexcept override { return te_; }
  const CubicLaneChangePath& path() const noexcept { return path_; }
  double path_start_x_m() const noexcept { return xs_; }
  double path_start_y_m() const noexcept { return ys_; }

 private:
  void Longitudinal(double t_s, double& x, double& v, double& a) const;
  double t0_, x0_, y0_, v0_, a0_, ts_, te_, xs_, ys_;
  CubicLaneChangePath path_;
};

}  // namespace safelane
