#include "safelane/core/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "safelane/core/math.hpp"

namespace safelane {

namespace {
void CheckFinite(const TrajectoryPoint& p) {
  if (!(std::isfinite(p.t_s) && std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.heading_rad) &&
        std::isfinite(p.speed_mps) && std::isfinite(p.accel_mps2)))
    throw std::invalid_argument("trajectory point at t = " + std::to_string(p.t_s) + " s is not finite");
}
}  // namespace

Trajectory::Trajectory(std::vector<TrajectoryPoint> points) {
  points_.reserve(points.size());
  for (const auto& p : points) Append(p);
}

void Trajectory::Append(const TrajectoryPoint& p) {
  CheckFinite(p);
  if (!points_.empty() && !(p.t_s > points_.back().t_s))
    throw std::invalid_argument("trajectory times must increase strictly: " + std::to_string(p.t_s) +
                                " s after " + std::to_string(points_.back().t_s) + " s");
  points_.push_back(p);
}

double Trajectory::start_time_s() const {
  if (points_.empty()) throw std::logic_error("empty trajectory has no start time");
  return points_.front().t_s;
}
double Trajectory::end_time_s() const {
  if (points_.empty()) throw std::logic_error("empty trajectory has no end time");
  return points_.back().t_s;
}

TrajectoryPoint Trajectory::Sample(double t_s) const {
  if (points_.empty()) throw std::logic_error("cannot sample an empty trajectory");
  auto extrapolate = [t_s](const TrajectoryPoint& end) {
    TrajectoryPoint p = end;
    const double dt = t_s - end.t_s;
    p.t_s = t_s;
    p.x_m += end.speed_mps * std::cos(end.heading_rad) * dt;
    p.y_m += end.speed_mps * std::sin(end.heading_rad) * dt;
    p.accel_mps2 = 0.0;
    return p;
  };
  if (t_s <= points_.front().t_s) return extrapolate(points_.front());
  if (t_s >= points_.back().t_s) return extrapolate(points_.back());
  const auto hi = std::upper_bound(points_.begin(), points_.end(), t_s,
                                   [](double t, const TrajectoryPoint& p) { return t < p.t_s; });
  const TrajectoryPoint& b = *hi;
  const TrajectoryPoint& a = *(hi - 1);
  const double w = (t_s - a.t_s) / (b.t_s - a.t_s);
  TrajectoryPoint p;
  p.t_s = t_s;
  p.x_m = a.x_m + w * (b.x_m - a.x_m);
  p.y_m = a.y_m + w * (b.y_m - a.y_m);
  p.heading_rad = WrapAngle(a.heading_rad + w * WrapAngle(b.heading_rad - a.heading_rad));
  p.speed_mps = a.speed_mps + w * (b.speed_mps - a.speed_mps);
  p.accel_mps2 = a.accel_mps2 + w * (b.accel_mps2 - a.accel_mps2);
  return p;
}

VehicleTrack ConstantSpeedTrack(int id, double x0_m, double y_m, double speed_mps, const VehicleGeometry& geometry,
                                double horizon_s, double step_s) {
  if (!(std::isfinite(horizon_s) && horizon_s >= 0.0 && std::isfinite(step_s) && step_s > 0.0))
    throw std::invalid_argument("ConstantSpeedTrack: needs horizon_s >= 0 and step_s > 0, got " +
                                std::to_string(horizon_s) + " s and " + std::to_string(step_s) + " s");
  VehicleTrack track;
  track.id = id;
  track.geometry = geometry;
  const int n = std::max(2, static_cast<int>(std::ceil(horizon_s / step_s)) + 1);
  std::vector<TrajectoryPoint> points;
  points.reserve(n);
  for (int k = 0; k < n; ++k) {
    TrajectoryPoint p;
    p.t_s = step_s * k;
    p.x_m = x0_m + speed_mps * p.t_s;
    p.y_m = y_m;
    p.speed_mps = speed_mps;
    points.push_back(p);
  }
  track.trajectory = Trajectory(std::move(points));
  return track;
}

}  // namespace safelane
