#pragma once
// Influence of the surrounding traffic on a planned lane change (docs/lane-change-analysis.md):
// a synthetic scene on the default three-lane highway (3.75 m lanes), the ego in lane 2 at
// `ego_speed_mps` changing to lane 3, with up to three vehicles driving at constant speed
// (predicted by constant velocity, which is then exact): the target-lane lead, the target-lane
// lag and the current-lane leader, each at a bumper-to-bumper gap and a speed relative to the
// ego (positive = faster than the ego). Three sweeps vary one vehicle's gap and relative speed
// with the others at their base values:
//   "lead"   : target-lane lead gap x its relative speed,
//   "lag"    : target-lane lag gap x its relative speed,
//   "leader" : current-lane leader gap x its relative speed.
// Each cell reports whether the planner (default parameters: start delay allowed) accepts the
// gap, the start delay, the duration and time to complete, the planned peak lateral
// acceleration, and the RAI (safety/risk.hpp) of the planned reference against the vehicles'
// trajectories over the manoeuvre (max RAI_gap, max RAI_field).
#include <limits>
#include <string>
#include <vector>

#include "safelane/core/geometry.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/safety/risk.hpp"

namespace safelane {

/// One surrounding vehicle of the sweep's scene; absent when !present.
struct SweepVehicle {
  bool present = true;
  double gap_m = 30.0;               ///< bumper to bumper, >= 0
  double relative_speed_mps = 0.0;   ///< its speed - the ego's
};

struct GapSweepScene {
  double ego_speed_mps = 25.0;  ///< 90 km/h (project choice: a free-flowing motorway)
  SweepVehicle lead{true, 40.0, 0.0};
  SweepVehicle lag{true, 30.0, 0.0};
  SweepVehicle leader{true, 60.0, 0.0};
  VehicleGeometry ego_geometry;
  VehicleGeometry other_geometry;
  void Validate(const std::string& prefix = "scene") const;
};

struct GapSweepCell {
  std::string sweep;            ///< "lead", "lag", "leader"
  double gap_m = 0.0;           ///< the swept vehicle's gap
  double relative_speed_mps = 0.0;
  bool accepted = false;
  std::string status;
  double start_delay_s = std::numeric_limits<double>::quiet_NaN();
  double duration_s = std::numeric_limits<double>::quiet_NaN();
  double time_to_complete_s = std::numeric_limits<double>::quiet_NaN();  ///< delay + duration
  double peak_lat_acc_mps2 = std::numeric_limits<double>::quiet_NaN();
  double max_rai_gap = std::numeric_limits<double>::quiet_NaN();
  double max_rai_field = std::numeric_limits<double>::quiet_NaN();
  double min_safety_margin_m = std::numeric_limits<double>::quiet_NaN();
};

/// Plans the scene's lane change and evaluates it (never throws for planner outcomes).
GapSweepCell EvaluateGapScene(const GapSweepScene& scene, const LaneChangePlanner& planner,
                              const RaiParameters& rai = {});

struct GapSweepOptions {
  GapSweepScene base;
  std::vector<double> gaps_m = {5, 10, 15, 20, 25, 30, 40, 50, 60, 80};
  std::vector<double> relative_speeds_mps = {-6, -4, -2, 0, 2, 4, 6};
  std::vector<std::string> sweeps = {"lead", "lag", "leader"};
  LaneChangePlannerParameters planner;  ///< the toolkit's defaults
  RaiParameters rai;
  void Validate(const std::string& prefix = "gap_sweep") const;
};

/// All cells, sweep by sweep, relative speed major, gap minor (ascending as given).
std::vector<GapSweepCell> RunGapSweep(const GapSweepOptions& options);

}  // namespace safelane
