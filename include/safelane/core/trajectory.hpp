#pragma once
// Time-stamped planar trajectories: what predictors produce, what the MPC samples, what
// the simulation records. Samples are kept sorted by time.
#include <cstddef>
#include <vector>

#include "safelane/core/geometry.hpp"

namespace safelane {

/// One sample of a vehicle's planar motion in the road frame.
struct TrajectoryPoint {
  double t_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double heading_rad = 0.0;  ///< yaw angle psi, 0 = along the road
  double speed_mps = 0.0;    ///< speed along the heading
  double accel_mps2 = 0.0;   ///< longitudinal acceleration
};

class Trajectory {
 public:
  Trajectory() = default;
  /// Throws std::invalid_argument when times are not strictly increasing or not finite.
  explicit Trajectory(std::vector<TrajectoryPoint> points);

  void Append(const TrajectoryPoint& p);  ///< throws when p.t_s is not after the last sample
  bool empty() const noexcept { return points_.empty(); }
  std::size_t size() const noexcept { return points_.size(); }
  const TrajectoryPoint& operator[](std::size_t i) const { return points_[i]; }
  const std::vector<TrajectoryPoint>& points() const noexcept { return points_; }
  double start_time_s() const;
  double end_time_s() const;

  /// Linear interpolation in time (heading interpolated along the shorter arc). Outside the
  /// sampled interval the motion is extrapolated with the end sample's speed and heading
  /// (constant velocity), so a short prediction still answers on a long horizon.
  TrajectoryPoint Sample(double t_s) const;

 private:
  std::vector<TrajectoryPoint> points_;
};

/// A trajectory together with the footprint of the vehicle that follows it.
struct VehicleTrack {
  int id = 0;
  VehicleGeometry geometry;
  Trajectory trajectory;
};

/// A vehicle driving along the road at constant speed: heading 0, y = y_m, x(t) = x0_m +
/// speed_mps t. Sampled at t_k = k step_s, k = 0 .. max(1, ceil(horizon_s / step_s)), with
/// x_k = x0_m + speed_mps t_k; Trajectory::Sample interpolates between the samples and
/// extrapolates at the same velocity beyond them, so the motion is x0 + v t at every time up to
/// rounding. The defaults give two samples, at 0 and 60 s, which is all Sample needs; with a
/// finer step, points() holds the motion at that rate (and interpolation rounds differently).
/// Throws std::invalid_argument unless horizon_s >= 0 and step_s > 0 are finite.
VehicleTrack ConstantSpeedTrack(int id, double x0_m, double y_m, double speed_mps, const VehicleGeometry& geometry = {},
                                double horizon_s = 60.0, double step_s = 60.0);

}  // namespace safelane
