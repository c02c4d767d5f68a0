#pragma once
// One recorded lane change as a training example of the learned lane-change planner
// (docs/lane-change-planner.md): the situation before the change (the network's input) and
// the change that followed (its target). Built from NGSIM tracks by
// analysis/lane_change_training_data.hpp; learned by planning/lstm_lane_change_planner.hpp.
//
// Frame (the same as the cubic planner's comparison with the drivers, analysis/planner_vs_drivers.hpp):
// local, a two-lane road whose lane centres are the driver's lateral position at the detected
// start and at the detected end, so the lane width W is the change's lateral displacement and
// the target lane centre is where the driver ended; lateral quantities are signed in the
// direction of the change (positive towards the target lane). Times from the detected start.
#include <array>
#include <limits>
#include <string>
#include <vector>

namespace safelane {

/// Features of one step of the situation window, in this order.
enum LaneChangeFeature : int {
  kLcSpeed = 0,            ///< own speed [m/s]
  kLcAccel,                ///< own longitudinal acceleration [m/s^2]
  kLcTargetOffset,         ///< lateral offset to the target lane centre, signed towards it [m] (-W at the start)
  kLcLateralSpeed,         ///< lateral speed, signed towards the target lane [m/s]
  kLcLeaderPresent,        ///< 1 when the data has a leader in the source lane, else 0
  kLcLeaderGap,            ///< front-to-front gap to it [m], clipped to kLcMaxGap_m (kLcMaxGap_m when none)
  kLcLeaderRelativeSpeed,  ///< its speed - own speed [m/s] (0 when none or unknown)
  kLcLaneWidth,            ///< W [m]: the lateral distance to cover
  // The target lane's leader (nearest ahead, front to front) and follower (nearest behind) where
  // the data has them: the simulation's traffic always, the NGSIM subset where another of its
  // sampled vehicles is there.
  kLcTargetLeaderPresent,            ///< 1 / 0
  kLcTargetLeaderGap,                ///< its front minus own front [m], clipped to kLcMaxGap_m (kLcMaxGap_m when none)
  kLcTargetLeaderRelativeSpeed,      ///< its speed - own speed [m/s] (0 when none)
  kLcTargetFollowerPresent,          ///< 1 / 0
  kLcTargetFollowerGap,              ///< own front minus its front [m], clipped to kLcMaxGap_m (kLcMaxGap_m when none)
  kLcTargetFollowerRelativeSpeed,    ///< its speed - own speed [m/s] (0 when none)
  kLaneChangeFeatureCount
};
constexpr double kLcMaxGap_m = 100.0;
inline const std::array<const char*, kLaneChangeFeatureCount>& LaneChangeFeatureNames() {
  static const std::array<const char*, kLaneChangeFeatureCount> names = {
      "speed_mps", "accel_mps2", "target_offset_m", "lateral_speed_mps", "leader_present",
      "leader_gap_m", "leader_relative_speed_mps", "lane_width_m", "target_leader_present", "target_leader_gap_m",
      "target_leader_relative_speed_mps", "target_follower_present", "target_follower_gap_m",
      "target_follower_relative_speed_mps"};
  return names;
}

/// Writes one neighbour's three consecutive features from `first` (kLcLeaderPresent or a target-lane
/// vehicle's ..Present): (1, gap clipped to kLcMaxGap_m, relative speed), or (0, kLcMaxGap_m, 0)
/// when there is none, so that "far away" and "none" look alike to the network.
inline void SetLaneChangeNeighbourFeatures(double* step, int first, bool present, double gap_m, double relative_speed_mps) {
  step[first] = present ? 1.0 : 0.0;
  step[first + 1] = present ? (gap_m < kLcMaxGap_m ? gap_m : kLcMaxGap_m) : kLcMaxGap_m;
  step[first + 2] = present ? relative_speed_mps : 0.0;
}

/// A vehicle of the situation the planned change is checked against, at the start of the change,
/// predicted at constant velocity over it.
struct LaneChangeNeighbour {
  enum class Lane { kSource, kTarget };
  Lane lane = Lane::kSource;
  bool ahead = true;          ///< ahead of the ego (a leader) or behind it (a follower)
  double gap_m = 0.0;         ///< its front minus the ego's front at the start [m] (negative behind)
  double speed_mps = 0.0;
  double length_m = 4.508;    ///< BMW 320i (METHODS.md) when the data has no length
};

struct LaneChangeExample {
  int vehicle_id = 0;
  int split = 0;              ///< Split of prediction/dataset.hpp (0 train, 1 validation, 2 test)
  int direction = 0;          ///< +1 to the left, -1 to the right (data frame)
  double start_time_s = 0.0;  ///< the detected start in the track's time
  double lane_width_m = 0.0;  ///< W = |lateral displacement| of the change
  double start_speed_mps = 0.0;  ///< longitudinal speed at the start (smoothed dx/dt) [m/s]
  double ego_length_m = 4.508, ego_width_m = 1.610;  ///< BMW 320i when the data has no size
  double window_period_s = 0.2;
  /// window_steps x kLaneChangeFeatureCount, step-major, the last step at the start of the change.
  std::vector<double> window;
  std::vector<LaneChangeNeighbour> neighbours;
  // The change that followed, on `points` instants u_k = k / points (k = 1..points) of its
  // duration: lateral progress (y(t) - y_start) / (y_end - y_start), 0 at the start and 1 at
  // the end, and the longitudinal position of the front from the start minus the constant-speed
  // extrapolation v0 t [m].
  double duration_s = 0.0;
  std::vector<double> lateral_fraction;
  std::vector<double> longitudinal_residual_m;

  int window_steps() const { return static_cast<int>(window.size()) / kLaneChangeFeatureCount; }
  int points() const { return static_cast<int>(lateral_fraction.size()); }
  double Feature(int step, int feature) const { return window[static_cast<std::size_t>(step * kLaneChangeFeatureCount + feature)]; }
};

}  // namespace safelane
