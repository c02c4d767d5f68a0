#pragma once
// Training data from the traffic simulation, in the per-vehicle metric format of the NGSIM
// US-101 subset (../shared/data/ngsim-us101-subset/README.md), so that the prediction module's
// subset reader and training pipeline read it unchanged: one CSV per vehicle under tracks/,
// columns Vehicle_ID, Frame_ID, Total_Frames, Global_Time, local_x(m), local_y(m), v_Vel(m),
// v_Acc(m), H_v_Vel(m), H_v_Acc(m), Space_Headway(m), Time_Headway, frames 0.1 s apart.
// local_x = lateral position of the front centre from the left road edge (positive to the
// right), local_y = longitudinal position of the front centre; headways to the simulated leader.
//
// Each episode: a straight multi-lane road with vehicles placed at a random density per lane,
// random truck share, drivers drawn from DriverDistribution, MOBIL lane changes, a few random
// braking events; a warm-up that is not recorded, then `duration_s` recorded at 10 Hz.
#include <cstdint>
#include <functional>
#include <string>

#include "safelane/traffic/random.hpp"

namespace safelane {

struct DatasetOptions {
  int episodes = 20;
  std::uint64_t seed = 1;
  double duration_s = 45.0;              ///< recorded per episode (NGSIM subset tracks: 26-106 s, median 51 s)
  double warmup_s = 15.0;                ///< simulated before recording, so the initial placement relaxes
  double time_step_s = 0.1;              ///< NGSIM's 10 Hz
  int lane_count = 5;
  double lane_width_m = 3.66;            ///< US-101's 12 ft lanes
  double road_length_m = 1000.0;         ///< initial placement stretch
  UniformRange density_veh_per_km_lane{10.0, 45.0};  ///< per episode (free flow to near capacity)
  UniformRange truck_fraction{0.0, 0.15};            ///< per episode
  int braking_events_per_episode = 3;    ///< random vehicles brake at random times
  UniformRange braking_decel_mps2{2.0, 5.0};
  UniformRange braking_duration_s{1.5, 4.0};
  void Validate(const std::string& prefix = "dataset") const;
};

struct DatasetStats {
  int episodes = 0;
  int tracks = 0;
  long rows = 0;
  int lane_changes = 0;          ///< completed during the recorded part
  int collisions = 0;            ///< agent-agent contacts (should be 0; reported, not hidden)
  double simulated_s = 0.0;      ///< traffic time simulated, warm-up included
  double traffic_wall_s = 0.0;   ///< wall time of the traffic model alone
  double wall_s = 0.0;           ///< everything, writing included
  long vehicle_steps = 0;
};

/// Writes out_dir/tracks/<Vehicle_ID>.csv, out_dir/README.md and out_dir/manifest.json
/// (settings, seed, statistics, provenance). Vehicle_ID = 1000 * (episode + 1) + agent id.
/// Throws InvalidParameter for bad options, std::runtime_error if a file cannot be written.
/// `on_episode(done, total)`, if given, is called after each finished episode (progress displays).
DatasetStats GenerateDataset(const std::string& out_dir, const DatasetOptions& options,
                             const std::function<void(int, int)>& on_episode = {});

}  // namespace safelane
