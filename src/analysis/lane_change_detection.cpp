#include "safelane/analysis/lane_change_detection.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "safelane/core/error.hpp"

namespace safelane {

void SavitzkyGolayOptions::Validate(const std::string& prefix) const {
  if (half_window < 1) throw InvalidParameter(prefix + ".half_window", "must be >= 1");
  if (order < 0) throw InvalidParameter(prefix + ".order", "must be >= 0");
  if (order >= 2 * half_window + 1)
    throw InvalidParameter(prefix + ".order", "must be below the window's 2 half_window + 1 samples");
}

std::vector<double> SavitzkyGolay(const std::vector<double>& values, double dt_s, int derivative,
                                  const SavitzkyGolayOptions& options) {
  options.Validate();
  detail::RequirePositive(dt_s, "savitzky_golay.dt_s");
  if (derivative < 0 || derivative > options.order)
    throw InvalidParameter("savitzky_golay.derivative", "must be in [0, order]");
  const int m = options.half_window, w = 2 * m + 1, p = options.order;
  const int n = static_cast<int>(values.size());
  if (n < w) throw InvalidParameter("savitzky_golay.values", "fewer samples than the window (" + std::to_string(w) + ")");
  // Least squares on the window positions j - c (c = evaluation point within the window): the
  // d-th derivative at the evaluation point is d! * coefficient d / dt^d. One filter row per
  // evaluation offset (the centre for interior samples, shifted ones near the ends).
  double factorial = 1.0;
  for (int k = 2; k <= derivative; ++k) factorial *= k;
  const double scale = factorial / std::pow(dt_s, derivative);
  auto filter_row = [&](int c) {
    Eigen::MatrixXd A(w, p + 1);
    for (int j = 0; j < w; ++j) {
      double v = 1.0;
      for (int k = 0; k <= p; ++k) {
        A(j, k) = v;
        v *= static_cast<double>(j - c);
      }
    }
    // Row `derivative` of the pseudo-inverse (A^T A)^-1 A^T, by a QR solve (well conditioned for small p).
    const Eigen::MatrixXd pinv = A.colPivHouseholderQr().solve(Eigen::MatrixXd::Identity(w, w));
    return Eigen::VectorXd(pinv.row(derivative).transpose() * scale);
  };
  std::vector<Eigen::VectorXd> rows(static_cast<std::size_t>(w));
  for (int c = 0; c < w; ++c) rows[static_cast<std::size_t>(c)] = filter_row(c);
  std::vector<double> out(values.size());
  for (int i = 0; i < n; ++i) {
    int first = i - m, c = m;
    if (first < 0) {
      c = i;
      first = 0;
    } else if (i + m >= n) {
      first = n - w;
      c = i - first;
    }
    const Eigen::VectorXd& r = rows[static_cast<std::size_t>(c)];
    double s = 0.0;
    for (int j = 0; j < w; ++j) s += r(j) * values[static_cast<std::size_t>(first + j)];
    out[static_cast<std::size_t>(i)] = s;
  }
  return out;
}

void LateralTrack::Validate(const std::string& prefix) const {
  detail::RequirePositive(dt_s, prefix + ".dt_s");
  detail::RequireFinite(t0_s, prefix + ".t0_s");
  const std::size_t n = x_m.size();
  if (y_m.size() != n) throw InvalidParameter(prefix + ".y_m", "length differs from x_m");
  if (speed_mps.size() != n) throw InvalidParameter(prefix + ".speed_mps", "length differs from x_m");
  if (gap_m.size() != n) throw InvalidParameter(prefix + ".gap_m", "length differs from x_m");
  if (lane.size() != n) throw InvalidParameter(prefix + ".lane", "length differs from x_m");
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(x_m[i]) || !std::isfinite(y_m[i]) || !std::isfinite(speed_mps[i]))
      throw InvalidParameter(prefix + "[" + std::to_string(i) + "]", "non-finite position or speed");
  geometry.Validate(prefix + ".geometry");
}

LateralTrack ToLateralTrack(const NgsimTrack& track) {
  LateralTrack t;
  t.vehicle_id = track.vehicle_id;
  t.dt_s = 0.1;  // NGSIM: 10 frames per second
  t.geometry = track.geometry;
  if (!track.records.empty()) t.t0_s = 0.1 * static_cast<double>(track.records.front().frame);
  for (const NgsimRecord& r : track.records) {
    t.x_m.push_back(r.x_m);
    t.y_m.push_back(r.y_m);
    t.speed_mps.push_back(r.speed_mps);
    t.gap_m.push_back(r.gap_m);
    t.lane.push_back(r.lane);
  }
  return t;
}

void LaneChangeDetectorOptions::Validate(const std::string& prefix) const {
  smoothing.Validate(prefix + ".smoothing");
  detail::RequireNonNegative(lateral_speed_threshold_mps, prefix + ".lateral_speed_threshold_mps");
  detail::RequireNonNegative(min_dwell_s, prefix + ".min_dwell_s");
  detail::RequirePositive(max_half_window_s, prefix + ".max_half_window_s");
  detail::RequireNonNegative(min_lateral_displacement_m, prefix + ".min_lateral_displacement_m");
  detail::RequirePositive(leader_speed_window_s, prefix + ".leader_speed_window_s");
  detail::RequireNonNegative(quiet_hold_s, prefix + ".quiet_hold_s");
}

namespace {

struct Crossing {
  std::size_t index;  // first sample in the new lane
  int from, to;
};

// Runs of constant known lane; a crossing between consecutive runs (unknown samples break runs).
std::vector<Crossing> DwellCrossings(const std::vector<int>& lane, std::size_t dwell) {
  struct Run {
    std::size_t begin, end;  // [begin, end)
    int lane;
  };
  std::vector<Run> runs;
  for (std::size_t i = 0; i < lane.size();) {
    std::size_t j = i;
    while (j < lane.size() && lane[j] == lane[i]) ++j;
    if (lane[i] != 0) runs.push_back({i, j, lane[i]});
    i = j;
  }
  // Merge short excursions: a run shorter than the dwell between two runs of the same lane is
  // jitter on a lane line; drop it and join its neighbours.
  bool merged = true;
  while (merged) {
    merged = false;
    for (std::size_t k = 1; k + 1 < runs.size(); ++k)
      if (runs[k].end - runs[k].begin < dwell && runs[k - 1].lane == runs[k + 1].lane &&
          runs[k - 1].end == runs[k].begin && runs[k].end == runs[k + 1].begin) {
        runs[k - 1].end = runs[k + 1].end;
        runs.erase(runs.begin() + static_cast<long>(k), runs.begin() + static_cast<long>(k) + 2);
        merged = true;
        break;
      }
  }
  std::vector<Crossing> out;
  for (std::size_t k = 1; k < runs.size(); ++k) {
    const Run &a = runs[k - 1], &b = runs[k];
    if (a.end != b.begin || a.lane == b.lane) continue;
    if (a.end - a.begin < dwell || b.end - b.begin < dwell) continue;
    out.push_back({b.begin, a.lane, b.lane});
  }
  return out;
}

}  // namespace

namespace {

// Peak and RMS lateral acceleration and jerk of the smoothed track over [s, e].
void LateralComfort(const DetectionResult& res, std::size_t s, std::size_t e, HumanLaneChange& h) {
  double sa = 0.0, sj = 0.0;
  for (std::size_t i = s; i <= e; ++i) {
    h.peak_lat_acc_mps2 = std::max(h.peak_lat_acc_mps2, std::abs(res.ay_mps2[i]));
    h.peak_lat_jerk_mps3 = std::max(h.peak_lat_jerk_mps3, std::abs(res.jy_mps3[i]));
    sa += res.ay_mps2[i] * res.ay_mps2[i];
    sj += res.jy_mps3[i] * res.jy_mps3[i];
  }
  const double cnt = static_cast<double>(e - s + 1);
  h.rms_lat_acc_mps2 = std::sqrt(sa / cnt);
  h.rms_lat_jerk_mps3 = std::sqrt(sj / cnt);
}

// The leader at the start s: its gap, and its speed from v + d(gap)/dt by a least-squares line
// over +- leader_speed_window_s, only when the gap exists throughout and does not jump (a jump
// means another leader).
void LeaderAtStart(const LateralTrack& track, std::size_t s, const std::vector<double>& vx,
                   const LaneChangeDetectorOptions& options, HumanLaneChange& h) {
  if (!std::isfinite(track.gap_m[s])) return;
  const std::size_t n = track.size();
  const double dt = track.dt_s;
  h.leader_gap_m = track.gap_m[s];
  const auto lw = static_cast<std::size_t>(std::llround(options.leader_speed_window_s / dt));
  const std::size_t a = s > lw ? s - lw : 0, b = std::min(n - 1, s + lw);
  bool ok = b > a;
  constexpr double kMaxGapStepPerSample_m = 2.0;  // > 20 m/s relative speed: a new leader
  for (std::size_t i = a; ok && i <= b; ++i) {
    if (!std::isfinite(track.gap_m[i])) ok = false;
    if (ok && i > a && std::abs(track.gap_m[i] - track.gap_m[i - 1]) > kMaxGapStepPerSample_m) ok = false;
  }
  if (!ok) return;
  double st = 0, sg = 0, stt = 0, stg = 0;
  const double m = static_cast<double>(b - a + 1);
  for (std::size_t i = a; i <= b; ++i) {
    const double t = dt * static_cast<double>(i - a);
    st += t;
    sg += track.gap_m[i];
    stt += t * t;
    stg += t * track.gap_m[i];
  }
  const double slope = (m * stg - st * sg) / (m * stt - st * st);
  h.leader_speed_mps = vx[s] + slope;
}

}  // namespace

DetectionResult DetectLaneChanges(const LateralTrack& track, const LaneChangeDetectorOptions& options) {
  options.Validate();
  track.Validate();
  DetectionResult res;
  const std::size_t n = track.size();
  const std::size_t w = static_cast<std::size_t>(2 * options.smoothing.half_window + 1);
  if (n < w) return res;
  const double dt = track.dt_s;
  res.y_smooth_m = SavitzkyGolay(track.y_m, dt, 0, options.smoothing);
  res.vy_mps = SavitzkyGolay(track.y_m, dt, 1, options.smoothing);
  res.ay_mps2 = SavitzkyGolay(track.y_m, dt, 2, options.smoothing);
  const bool with_jerk = options.smoothing.order >= 3;
  res.jy_mps3 = with_jerk ? SavitzkyGolay(track.y_m, dt, 3, options.smoothing) : std::vector<double>(n, 0.0);
  const std::vector<double> x_s = SavitzkyGolay(track.x_m, dt, 0, options.smoothing);
  const std::vector<double> vx = SavitzkyGolay(track.x_m, dt, 1, options.smoothing);

  const auto dwell = static_cast<std::size_t>(std::llround(options.min_dwell_s / dt));
  const auto half = static_cast<std::size_t>(std::llround(options.max_half_window_s / dt));
  const auto hold = static_cast<std::size_t>(std::llround(options.quiet_hold_s / dt));
  const std::vector<Crossing> crossings = DwellCrossings(track.lane, std::max<std::size_t>(dwell, 1));
  res.crossings = static_cast<int>(crossings.size());
  // Samples within the smoothing half window of a track end have a one-sided fit: a start or
  // end there is not trusted.
  const std::size_t edge = static_cast<std::size_t>(options.smoothing.half_window);

  for (std::size_t k = 0; k < crossings.size(); ++k) {
    const Crossing& c = crossings[k];
    const double y_from = res.y_smooth_m[c.index > 0 ? c.index - 1 : 0];
    // Direction from the motion across the line (robust to any lane numbering).
    const int dir = res.y_smooth_m[c.index] >= y_from ? +1 : -1;
    const std::size_t lo_bound = std::max<std::size_t>(k > 0 ? crossings[k - 1].index : 0, c.index > half ? c.index - half : 0);
    const std::size_t hi_bound = std::min<std::size_t>(k + 1 < crossings.size() ? crossings[k + 1].index : n - 1,
                                                       std::min(n - 1, c.index + half));
    auto slow = [&](std::size_t i) { return dir * res.vy_mps[i] <= options.lateral_speed_threshold_mps; };
    // A start (end) is a slow sample that stays slow for quiet_hold_s before (after) it: a
    // pause of the lateral motion shorter than that (NGSIM has them, e.g. where trajectories
    // of two cameras are joined) does not split a change.
    auto quiet_before = [&](std::size_t i) {
      for (std::size_t j = 0; j <= hold; ++j)
        if (j > i || !slow(i - j)) return j > i;
      return true;
    };
    auto quiet_after = [&](std::size_t i) {
      for (std::size_t j = 0; j <= hold; ++j)
        if (i + j >= n || !slow(i + j)) return i + j >= n;
      return true;
    };
    std::size_t s = c.index;
    while (s > lo_bound && !(slow(s) && quiet_before(s))) --s;
    std::size_t e = c.index;
    while (e < hi_bound && !(slow(e) && quiet_after(e))) ++e;
    HumanLaneChange h;
    h.start_bounded = !slow(s);
    h.end_bounded = !slow(e);
    if (s < edge || e + edge >= n) {
      ++res.dropped_at_track_end;
      continue;
    }
    h.lateral_displacement_m = res.y_smooth_m[e] - res.y_smooth_m[s];
    if (std::abs(h.lateral_displacement_m) < options.min_lateral_displacement_m) {
      ++res.dropped_small;
      continue;
    }
    h.vehicle_id = track.vehicle_id;
    h.from_lane = c.from;
    h.to_lane = c.to;
    h.direction = dir;
    h.start_index = s;
    h.crossing_index = c.index;
    h.end_index = e;
    h.start_time_s = track.t0_s + dt * static_cast<double>(s);
    h.crossing_time_s = track.t0_s + dt * static_cast<double>(c.index);
    h.end_time_s = track.t0_s + dt * static_cast<double>(e);
    h.duration_s = h.end_time_s - h.start_time_s;
    h.distance_m = x_s[e] - x_s[s];
    h.start_x_m = x_s[s];
    h.start_y_m = res.y_smooth_m[s];
    h.end_y_m = res.y_smooth_m[e];
    h.start_heading_rad = std::atan2(res.vy_mps[s], vx[s]);
    h.start_speed_mps = std::hypot(vx[s], res.vy_mps[s]);
    h.mean_accel_mps2 = h.duration_s > 0.0 ? (vx[e] - vx[s]) / h.duration_s : 0.0;
    LateralComfort(res, s, e, h);
    LeaderAtStart(track, s, vx, options, h);
    res.changes.push_back(h);
  }
  return res;
}

}  // namespace safelane
