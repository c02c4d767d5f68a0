#pragma once
// Human lane changes in recorded trajectories (docs/lane-change-analysis.md).
//
// Smoothing: NGSIM positions are raw video-tracking output with decimetre noise; differentiated
// twice or three times they give lateral accelerations and jerks that are mostly noise (Punzo,
// Borzacchiello, Ciuffo, Transp. Res. C 19(6), 2011; Thiemann, Treiber, Kesting, TRR 2088, 2008).
// Every derivative here is a Savitzky-Golay derivative (Savitzky & Golay, Anal. Chem. 36(8),
// 1964): the d-th derivative at sample i of the least-squares polynomial of degree p fitted to
// the 2m + 1 samples around i (near the ends of a track the window is shifted inside, so every
// sample has a full-window fit). It is a local polynomial fit, so a cubic or quintic lateral
// profile with no noise comes out exact (p >= profile degree), while noise is averaged over the
// window. The window (default 2.1 s, p = 3) is the project's choice; docs give its sensitivity.
//
// Detection rule (project's own, docs/lane-change-analysis.md):
//  1. lane per sample from the data (NGSIM Lane_ID, or the subset's local_x boundaries);
//  2. a crossing is a lane change when the vehicle was at least min_dwell_s in the old lane
//     before it and stays at least min_dwell_s in the new lane after it (jitter on a lane line
//     is not a change); the crossing time is the first sample in the new lane;
//  3. the start is the last sample before the crossing where the smoothed lateral velocity,
//     signed in the direction of the change, is at or below lateral_speed_threshold_mps and
//     stays there for quiet_hold_s before it; the end the first such sample after the crossing
//     that stays slow for quiet_hold_s after it (so a short pause of the lateral motion does not
//     split a change); both are bounded by max_half_window_s around the crossing and by the
//     neighbouring changes' crossings;
//  4. a change whose window touches the first or last samples of the track (where the start
//     or end may be missing) or whose lateral displacement is below
//     min_lateral_displacement_m is dropped (counted in the report).
#include <limits>
#include <string>
#include <vector>

#include "safelane/prediction/ngsim.hpp"

namespace safelane {

/// Savitzky-Golay smoothing and differentiation of equally spaced samples.
struct SavitzkyGolayOptions {
  int half_window = 10;  ///< m: the fit uses 2m + 1 samples (default 2.1 s at 10 Hz; project choice)
  int order = 3;         ///< p: polynomial degree (3: exact on the cubic path and on cubic segments)
  void Validate(const std::string& prefix = "savitzky_golay") const;
};

/// The `derivative`-th derivative (0 = smoothed values) of `values` sampled every `dt_s`.
/// Throws InvalidParameter when there are fewer than 2m + 1 samples, derivative > order, or
/// dt_s <= 0.
std::vector<double> SavitzkyGolay(const std::vector<double>& values, double dt_s, int derivative,
                                  const SavitzkyGolayOptions& options = {});

/// One vehicle's equally spaced samples (road frame: x along the road, y to the left).
struct LateralTrack {
  int vehicle_id = 0;
  double t0_s = 0.0;
  double dt_s = 0.1;
  std::vector<double> x_m;        ///< longitudinal position (front centre for NGSIM)
  std::vector<double> y_m;        ///< lateral position, positive to the left
  std::vector<double> speed_mps;  ///< recorded speed (NGSIM v_Vel)
  std::vector<double> gap_m;      ///< front-to-front headway to the leader; NaN = none
  std::vector<int> lane;          ///< lane number of the data (any numbering); 0 = unknown
  VehicleGeometry geometry;
  std::size_t size() const noexcept { return x_m.size(); }
  /// Throws InvalidParameter when the columns differ in length or dt_s <= 0.
  void Validate(const std::string& prefix = "track") const;
};

/// From a reader's track (frames 0.1 s apart, no gaps: TrackAssembler guarantees that).
LateralTrack ToLateralTrack(const NgsimTrack& track);

struct LaneChangeDetectorOptions {
  SavitzkyGolayOptions smoothing;            ///< for every derivative
  double lateral_speed_threshold_mps = 0.15; ///< start/end: |v_y| falls to this (project choice)
  double min_dwell_s = 1.0;                  ///< in the old lane before and the new lane after (as the subset README counts)
  double max_half_window_s = 8.0;            ///< start >= crossing - this, end <= crossing + this
  double quiet_hold_s = 1.0;                 ///< start/end: slow for this long before/after (project choice)
  double min_lateral_displacement_m = 1.5;   ///< below: not a lane change (drift on a lane line)
  double leader_speed_window_s = 1.0;        ///< leader speed from d(gap)/dt over +- this around the start
  void Validate(const std::string& prefix = "detector") const;
};

/// One human lane change and its comfort / efficiency figures.
struct HumanLaneChange {
  int vehicle_id = 0;
  int from_lane = 0, to_lane = 0;  ///< the data's lane numbers
  int direction = 0;               ///< +1 to the left (+y), -1 to the right
  std::size_t start_index = 0, crossing_index = 0, end_index = 0;
  double start_time_s = 0.0, crossing_time_s = 0.0, end_time_s = 0.0;
  double duration_s = 0.0;         ///< end - start
  double distance_m = 0.0;         ///< x(end) - x(start)
  double lateral_displacement_m = 0.0;  ///< smoothed y(end) - y(start), signed
  bool start_bounded = false;      ///< the start hit max_half_window_s or the previous crossing
  bool end_bounded = false;
  // The state at the start (smoothed): what the planner starts from.
  double start_x_m = 0.0, start_y_m = 0.0, start_heading_rad = 0.0, start_speed_mps = 0.0;
  double end_y_m = 0.0;
  double mean_accel_mps2 = 0.0;    ///< (v(end) - v(start)) / duration, recorded speed
  // Comfort over [start, end]: road-frame lateral acceleration y_tt and jerk y_ttt.
  double peak_lat_acc_mps2 = 0.0, rms_lat_acc_mps2 = 0.0;
  double peak_lat_jerk_mps3 = 0.0, rms_lat_jerk_mps3 = 0.0;
  // Leader at the start, where the data has it (NaN otherwise).
  double leader_gap_m = std::numeric_limits<double>::quiet_NaN();     ///< front to front
  double leader_speed_mps = std::numeric_limits<double>::quiet_NaN(); ///< v + d(gap)/dt (estimated)
};

struct DetectionResult {
  std::vector<HumanLaneChange> changes;
  int crossings = 0;            ///< lane crossings that passed the dwell test
  int dropped_at_track_end = 0; ///< window touched the track's first/last samples
  int dropped_small = 0;        ///< displacement below min_lateral_displacement_m
  // The smoothed series (same length as the track), for plots.
  std::vector<double> y_smooth_m, vy_mps, ay_mps2, jy_mps3;
};

/// Detects the lane changes of one track. Throws InvalidParameter on invalid options or a
/// malformed track; a track shorter than the smoothing window gives no change.
DetectionResult DetectLaneChanges(const LateralTrack& track, const LaneChangeDetectorOptions& options = {});

}  // namespace safelane
