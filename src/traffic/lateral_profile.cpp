#include "safelane/traffic/lateral_profile.hpp"

#include <algorithm>

namespace safelane {

namespace {
double Phase(const LateralProfile& p, double t) { return std::clamp((t - p.start_time_s) / p.duration_s, 0.0, 1.0); }
}  // namespace

double LateralProfile::Position(double t) const {
  const double s = Phase(*this, t);
  return start_y_m + (end_y_m - start_y_m) * s * s * s * (10.0 + s * (-15.0 + 6.0 * s));
}

double LateralProfile::Velocity(double t) const {
  if (t <= start_time_s || t >= end_time_s()) return 0.0;
  const double s = Phase(*this, t);
  return (end_y_m - start_y_m) / duration_s * 30.0 * s * s * (1.0 - s) * (1.0 - s);
}

double LateralProfile::Acceleration(double t) const {
  if (t <= start_time_s || t >= end_time_s()) return 0.0;
  const double s = Phase(*this, t);
  return (end_y_m - start_y_m) / (duration_s * duration_s) * 60.0 * s * (1.0 - s) * (1.0 - 2.0 * s);
}

}  // namespace safelane
