#pragma once
// Hand-made tracks for the analysis tests: a quintic (minimum-jerk) lateral profile
//   y(t) = y0 + W (10 s^3 - 15 s^4 + 6 s^5),  s = (t - t1) / T in [0, 1],
// whose derivatives are known in closed form: peak |y_tt| = 10 W / (sqrt(3) T^2) at
// s = (3 - sqrt(3)) / 6, peak |y_ttt| = 60 W / T^3 at the ends.
#include <cmath>
#include <functional>
#include <random>

#include "safelane/analysis/lane_change_detection.hpp"
#include "safelane/prediction/ngsim.hpp"

namespace safelane::test {

struct Quintic {
  double t1_s, duration_s, offset_m;
  double S(double t) const { return std::clamp((t - t1_s) / duration_s, 0.0, 1.0); }
  double Y(double t) const {
    const double s = S(t);
    return offset_m * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
  }
  double Vy(double t) const {
    const double s = S(t);
    return offset_m / duration_s * 30.0 * s * s * (1.0 - s) * (1.0 - s);
  }
  double Ay(double t) const {
    if (t < t1_s || t > t1_s + duration_s) return 0.0;
    const double s = S(t);
    return offset_m / (duration_s * duration_s) * (60.0 * s - 180.0 * s * s + 120.0 * s * s * s);
  }
  double PeakAccel() const { return 10.0 * std::abs(offset_m) / (std::sqrt(3.0) * duration_s * duration_s); }
};

/// A track at 10 Hz along x at constant speed with lateral position y(t); the lane is 1 below
/// y = boundary_m and 2 above (any numbering works: the detector reads direction from y).
inline LateralTrack MakeTrack(double length_s, double speed_mps, const std::function<double(double)>& y,
                              double noise_sd_m = 0.0, unsigned seed = 7, double boundary_m = 1.8) {
  LateralTrack tr;
  tr.vehicle_id = 1;
  tr.dt_s = 0.1;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const int n = static_cast<int>(std::lround(length_s / tr.dt_s)) + 1;
  for (int i = 0; i < n; ++i) {
    const double t = tr.dt_s * i;
    const double yi = y(t) + (noise_sd_m > 0.0 ? noise_sd_m * noise(rng) : 0.0);
    tr.x_m.push_back(speed_mps * t);
    tr.y_m.push_back(yi);
    tr.speed_mps.push_back(speed_mps);
    tr.gap_m.push_back(std::numeric_limits<double>::quiet_NaN());
    tr.lane.push_back(yi < boundary_m ? 1 : 2);
  }
  return tr;
}

/// The first time after `from` at which f rises to `level` (bisection on a 1 ms scan).
inline double FirstCrossing(const std::function<double(double)>& f, double level, double from, double to) {
  for (double t = from; t < to; t += 1e-3)
    if (f(t) >= level) return t;
  return to;
}

// A reader's track of a synthetic one: frames 0.. of recording `scene_ms` (its Global_Time origin).
inline NgsimTrack ToReaderTrack(const LateralTrack& lt, int id, long long scene_ms) {
  NgsimTrack t;
  t.vehicle_id = id;
  for (std::size_t i = 0; i < lt.size(); ++i) {
    NgsimRecord r;
    r.vehicle_id = id;
    r.frame = static_cast<long>(i);
    r.global_time_ms = scene_ms + 100 * static_cast<long long>(i);
    r.x_m = lt.x_m[i];
    r.y_m = lt.y_m[i];
    r.speed_mps = lt.speed_mps[i];
    r.gap_m = lt.gap_m[i];
    r.lane = lt.lane[i];
    t.records.push_back(r);
  }
  return t;
}

}  // namespace safelane::test
