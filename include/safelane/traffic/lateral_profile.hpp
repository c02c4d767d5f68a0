#pragma once
// Lateral motion of a lane change executed by a traffic agent: a quintic in time from rest to
// rest (the minimum-jerk profile, Flash & Hogan, J. Neurosci. 5(7), 1985; used for lane changes
// e.g. by Werling et al., ICRA 2010):
//   y(t) = y0 + (y1 - y0) (10 s^3 - 15 s^4 + 6 s^5),   s = (t - t0) / T, clamped to [0, 1],
// so y, y' and y'' are continuous at both ends with y'(t0) = y'(t0 + T) = y''(.) = 0.
// Peak lateral speed 1.875 |y1 - y0| / T, peak lateral acceleration 5.7735 |y1 - y0| / T^2.
#include <string>

namespace safelane {

struct LateralProfile {
  double start_time_s = 0.0;
  double duration_s = 4.0;
  double start_y_m = 0.0;
  double end_y_m = 0.0;

  double Position(double t_s) const;
  double Velocity(double t_s) const;
  double Acceleration(double t_s) const;
  double end_time_s() const { return start_time_s + duration_s; }
  bool Finished(double t_s) const { return t_s >= end_time_s(); }
};

}  // namespace safelane
