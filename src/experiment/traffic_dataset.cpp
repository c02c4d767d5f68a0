#include "safelane/experiment/traffic_dataset.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/version.hpp"
#include "safelane/prediction/nn.hpp"
#include "core/provenance_json.hpp"
#include "safelane/traffic/traffic_world.hpp"

namespace safelane {

namespace {
using Clock = std::chrono::steady_clock;
constexpr long long kEpochMs = 1000000000000LL;  // Global_Time origin of generated data (2001-09-09), arbitrary
constexpr long kFramesPerEpisode = 100000;       // Frame_ID = (episode + 1) * kFramesPerEpisode + frame
constexpr int kIdsPerEpisode = 1000;             // Vehicle_ID = (episode + 1) * kIdsPerEpisode + agent id
constexpr double kNoLeaderTimeHeadway_s = 9999.99;  // the subset's "no leader" value (its README)
constexpr double kMinSpeedForHeadway_mps = 0.1;     // time headway undefined at standstill

struct Row {
  double local_x, local_y, v, a, gap, thw;
};

std::string CommandLine(const DatasetOptions& o, const std::string& out) {
  std::ostringstream s;
  s << "safelane generate-dataset --out " << out << " --seed " << o.seed << " --episodes " << o.episodes
    << " --duration " << o.duration_s << " --warmup " << o.warmup_s << " --lanes " << o.lane_count << " --lane-width "
    << o.lane_width_m << " --road-length " << o.road_length_m << " --density " << o.density_veh_per_km_lane.min << ' '
    << o.density_veh_per_km_lane.max << " --truck-fraction " << o.truck_fraction.min << ' ' << o.truck_fraction.max
    << " --braking-events " << o.braking_events_per_episode;
  return s.str();
}
}  // namespace

void DatasetOptions::Validate(const std::string& prefix) const {
  if (episodes < 1 || episodes > 100000) throw InvalidParameter(prefix + ".episodes", "must be in [1, 100000]");
  detail::RequireInRange(duration_s, 1.0, 3600.0, prefix + ".duration_s");
  detail::RequireInRange(warmup_s, 0.0, 3600.0, prefix + ".warmup_s");
  detail::RequireInRange(time_step_s, 0.1, 0.1, prefix + ".time_step_s");  // the subset format is 10 Hz
  if (lane_count < 1 || lane_count > 10) throw InvalidParameter(prefix + ".lane_count", "must be in [1, 10]");
  detail::RequireInRange(lane_width_m, 2.5, 5.0, prefix + ".lane_width_m");
  detail::RequireInRange(road_length_m, 50.0, 20000.0, prefix + ".road_length_m");
  density_veh_per_km_lane.Validate(prefix + ".density_veh_per_km_lane", 0.5, 120.0);
  truck_fraction.Validate(prefix + ".truck_fraction", 0.0, 1.0);
  if (braking_events_per_episode < 0 || braking_events_per_episode > 1000)
    throw InvalidParameter(prefix + ".braking_events_per_episode", "must be in [0, 1000]");
  braking_decel_mps2.Validate(prefix + ".braking_decel_mps2", 0.1, 12.0);
  braking_duration_s.Validate(prefix + ".braking_duration_s", 0.1, 60.0);
  if (road_length_m / 1000.0 * density_veh_per_km_lane.max * 1.7 * lane_count >= kIdsPerEpisode - 1)
    throw InvalidParameter(prefix + ".road_length_m", "too many vehicles per episode (at most 998): shorten the road or lower the density");
}

namespace {

// One episode's vehicles: per lane, positions at the drawn density (spacing x U(0.6, 1.4), at
// least a body length + 6 m) and the IDM equilibrium speed of the gap ahead (front vehicle: near v0).
std::vector<AgentState> PlaceAgents(const Highway& highway, const DatasetOptions& o, double density, double trucks,
                                    SimRandom& rng) {
  const double mean_spacing = 1000.0 / density;
  std::vector<AgentState> agents;
  int next_id = 1;
  for (int lane = 1; lane <= o.lane_count; ++lane) {
    std::vector<AgentState> in_lane;
    double x = rng.Uniform(0.0, mean_spacing);
    while (x < o.road_length_m) {
      AgentState a;
      a.id = next_id++;
      a.type = rng.Uniform01() < trucks ? AgentType::kTruck : AgentType::kCar;
      a.vehicle = AgentVehicle::For(a.type);
      a.driver = DriverDistribution::For(a.type).Sample(rng);
      a.x_m = x;
      a.y_m = highway.LaneCenterY(lane);
      a.lane = a.from_lane = lane;
      in_lane.push_back(a);
      x += std::max(mean_spacing * rng.Uniform(0.6, 1.4), a.vehicle.geometry.length_m + 6.0);
    }
    for (std::size_t i = 0; i < in_lane.size(); ++i) {
      AgentState& a = in_lane[i];
      if (i + 1 < in_lane.size()) {
        const AgentState& l = in_lane[i + 1];
        const double gap = l.x_m - a.x_m - 0.5 * (l.vehicle.geometry.length_m + a.vehicle.geometry.length_m);
        a.speed_mps = IdmEquilibriumSpeed(a.driver.idm, gap);
      } else {
        a.speed_mps = a.driver.idm.desired_speed_mps * rng.Uniform(0.8, 1.0);
      }
    }
    agents.insert(agents.end(), in_lane.begin(), in_lane.end());
  }
  return agents;
}

// Random vehicles that brake once each, inside the recorded part of the episode.
std::vector<ScriptedEvent> DrawBrakingEvents(const std::vector<AgentState>& agents, const DatasetOptions& o, SimRandom& rng) {
  std::vector<ScriptedEvent> events;
  if (agents.empty()) return events;
  for (int k = 0; k < o.braking_events_per_episode; ++k) {
    ScriptedEvent ev;
    ev.kind = ScriptedEvent::Kind::kBrake;
    const AgentState& who = agents[static_cast<std::size_t>(rng.UniformInt(0, static_cast<int>(agents.size()) - 1))];
    ev.agent_id = who.id;
    ev.time_s = rng.Uniform(o.warmup_s, o.warmup_s + std::max(0.0, o.duration_s - 5.0));
    ev.decel_mps2 = std::min(o.braking_decel_mps2.Sample(rng), who.vehicle.max_decel_mps2);
    ev.duration_s = o.braking_duration_s.Sample(rng);
    events.push_back(ev);
  }
  return events;
}

// One row per vehicle and recorded step, in the subset's frame (local x from the left edge).
Row RowOf(const TrafficWorld& world, const AgentState& a, double left_edge) {
  const double half = 0.5 * a.vehicle.geometry.length_m, h = a.heading_rad();
  Row r;
  r.local_x = left_edge - (a.y_m + half * std::sin(h));
  r.local_y = a.x_m + half * std::cos(h);
  r.v = std::hypot(a.speed_mps, a.lateral_speed_mps);
  r.a = a.accel_mps2;
  const Neighbour l = world.Leader(a.id);
  if (l.exists()) {
    r.gap = (l.x_m + 0.5 * l.length_m) - (a.x_m + half);
    r.thw = a.speed_mps > kMinSpeedForHeadway_mps ? r.gap / a.speed_mps : kNoLeaderTimeHeadway_s;
  } else {
    r.gap = 0.0;
    r.thw = kNoLeaderTimeHeadway_s;
  }
  return r;
}

// The warm-up (simulated, not recorded), then the recorded steps; the lane changes while
// recording are counted into the statistics.
std::vector<std::vector<Row>> SimulateAndRecord(TrafficWorld& world, int warm_steps, int rec_steps, double dt,
                                                double left_edge, DatasetStats& st, int& episode_changes) {
  const auto t0 = Clock::now();
  for (int k = 0; k < warm_steps; ++k) world.Step(dt);
  st.traffic_wall_s += std::chrono::duration<double>(Clock::now() - t0).count();
  std::vector<int> changes_before(world.agents().size());
  for (std::size_t i = 0; i < world.agents().size(); ++i) changes_before[i] = world.agents()[i].lane_changes;
  std::vector<std::vector<Row>> rows(world.agents().size());
  for (auto& r : rows) r.reserve(static_cast<std::size_t>(rec_steps + 1));
  for (int k = 0; k <= rec_steps; ++k) {
    if (k > 0) {
      const auto t1 = Clock::now();
      world.Step(dt);
      st.traffic_wall_s += std::chrono::duration<double>(Clock::now() - t1).count();
    }
    for (std::size_t i = 0; i < world.agents().size(); ++i) rows[i].push_back(RowOf(world, world.agents()[i], left_edge));
  }
  st.simulated_s += (warm_steps + rec_steps) * dt;
  st.vehicle_steps += static_cast<long>(world.agents().size()) * (warm_steps + rec_steps);
  episode_changes = 0;
  for (std::size_t i = 0; i < world.agents().size(); ++i) episode_changes += world.agents()[i].lane_changes - changes_before[i];
  st.lane_changes += episode_changes;
  st.collisions += static_cast<int>(world.collisions().size());
  return rows;
}

// tracks/<Vehicle_ID>.csv of one vehicle in the subset's columns.
void WriteTrackFile(const std::string& path, long vid, int episode, const std::vector<Row>& rs, double dt) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << "Vehicle_ID,Frame_ID,Total_Frames,Global_Time,local_x(m),local_y(m),v_Vel(m),v_Acc(m),H_v_Vel(m),"
          "H_v_Acc(m),Space_Headway(m),Time_Headway\n";
    char buf[400];
    double prev_h = 0.0;
    for (std::size_t k = 0; k < rs.size(); ++k) {
      const long frame = static_cast<long>(episode + 1) * kFramesPerEpisode + static_cast<long>(k);
      const long long gt = kEpochMs + static_cast<long long>(frame) * 100;
      char hv[64] = "", ha[64] = "";
      if (k >= 1) {
        const double h = std::abs(rs[k].local_x - rs[k - 1].local_x) / dt;
        std::snprintf(hv, sizeof hv, "%.10g", h);
        if (k >= 2) std::snprintf(ha, sizeof ha, "%.10g", std::abs(h - prev_h) / (2.0 * dt));
        prev_h = h;
      }
      std::snprintf(buf, sizeof buf, "%ld,%ld,%zu,%lld,%.10g,%.10g,%.10g,%.10g,%s,%s,%.10g,%.10g\n", vid, frame,
                    rs.size(), gt, rs[k].local_x, rs[k].local_y, rs[k].v, rs[k].a, hv, ha, rs[k].gap, rs[k].thw);
      os << buf;
    }
  });
}

nlohmann::json ManifestJson(const DatasetOptions& o, const std::string& cmd, const std::vector<double>& boundaries,
                            const DatasetStats& st, const nlohmann::json& episodes_json) {
  return {
      {"generator", "safelane generate-dataset"},
      {"command", cmd},
      {"seed", o.seed},
      {"settings", {{"episodes", o.episodes}, {"duration_s", o.duration_s}, {"warmup_s", o.warmup_s},
                    {"time_step_s", o.time_step_s}, {"lane_count", o.lane_count}, {"lane_width_m", o.lane_width_m},
                    {"road_length_m", o.road_length_m},
                    {"density_veh_per_km_lane", {o.density_veh_per_km_lane.min, o.density_veh_per_km_lane.max}},
                    {"truck_fraction", {o.truck_fraction.min, o.truck_fraction.max}},
                    {"braking_events_per_episode", o.braking_events_per_episode},
                    {"braking_decel_mps2", {o.braking_decel_mps2.min, o.braking_decel_mps2.max}},
                    {"braking_duration_s", {o.braking_duration_s.min, o.braking_duration_s.max}}}},
      {"lane_boundaries_local_x_m", boundaries},
      {"statistics", {{"episodes", st.episodes}, {"tracks", st.tracks}, {"rows", st.rows},
                      {"lane_changes", st.lane_changes}, {"collisions", st.collisions},
                      {"simulated_s", st.simulated_s}, {"traffic_wall_s", st.traffic_wall_s}}},
      {"episodes", episodes_json},
      {"provenance", ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()))}};
}

// The data set's README: how it was made and what its columns hold.
void WriteReadme(const std::string& out_dir, const DatasetOptions& o, const std::string& cmd,
                 const std::vector<double>& boundaries, const DatasetStats& st) {
  namespace fs = std::filesystem;
  const BuildInfo& b = GetBuildInfo();
  std::ostringstream bl;
  for (std::size_t k = 0; k < boundaries.size(); ++k) bl << (k ? ", " : "") << boundaries[k];
  WriteFileAtomically((fs::path(out_dir) / "README.md").string(), [&](std::ostream& os) {
    os << "# Simulated highway traffic: " << st.tracks << " vehicle tracks at 10 Hz\n\n"
       << "Generated by safelane " << b.version << " (commit " << b.commit << ") with\n\n    " << cmd << "\n\n"
       << "Seed " << o.seed << ". The same command and seed reproduce these files byte for byte on the same build.\n\n"
       << "## What was simulated\n"
       << o.episodes << " independent episodes on a straight " << o.lane_count << "-lane road (" << o.lane_width_m
       << " m lanes). Each episode draws a density per lane in [" << o.density_veh_per_km_lane.min << ", "
       << o.density_veh_per_km_lane.max << "] veh/km and a truck share in [" << o.truck_fraction.min << ", "
       << o.truck_fraction.max << "], places vehicles over " << o.road_length_m
       << " m at that density (spacing x U(0.6, 1.4)) at the IDM equilibrium speed of their gap, and draws every\n"
       << "driver's IDM (Treiber, Hennecke, Helbing 2000) and MOBIL (Kesting, Treiber, Helbing 2007) parameters from\n"
       << "the distributions of docs/simulation.md. Lane changes follow MOBIL (symmetric rules) along a quintic lateral\n"
       << "profile; " << o.braking_events_per_episode << " random vehicles per episode brake at U(" << o.braking_decel_mps2.min
       << ", " << o.braking_decel_mps2.max << ") m/s^2 for U(" << o.braking_duration_s.min << ", "
       << o.braking_duration_s.max << ") s. The first " << o.warmup_s << " s of each episode are simulated but not\n"
       << "recorded; then " << o.duration_s << " s are recorded at 10 Hz.\n\n"
       << "Statistics: " << st.tracks << " tracks, " << st.rows << " rows, " << st.lane_changes
       << " completed lane changes while recording, " << st.collisions << " vehicle contacts.\n\n"
       << "## Layout and columns\n"
       << "`tracks/<Vehicle_ID>.csv`, one vehicle each, every frame 0.1 s apart, with the columns of the NGSIM US-101\n"
       << "metric subset (../shared/data/ngsim-us101-subset/README.md):\n\n"
       << "| column | here |\n|---|---|\n"
       << "| Vehicle_ID | 1000 x (episode + 1) + vehicle number |\n"
       << "| Frame_ID | 100000 x (episode + 1) + frame; frames of one episode are simultaneous |\n"
       << "| Total_Frames | frames in this file |\n"
       << "| Global_Time | " << kEpochMs << " + 100 x Frame_ID (ms; an arbitrary origin) |\n"
       << "| local_x(m) | lateral position of the front centre from the left road edge (to the right) |\n"
       << "| local_y(m) | longitudinal position of the front centre |\n"
       << "| v_Vel(m) | speed (m/s) |\n"
       << "| v_Acc(m) | longitudinal acceleration (m/s^2), not clipped (NGSIM clips at about +-3.45) |\n"
       << "| H_v_Vel(m) | abs(d local_x / dt) by frame differences; empty on the first row |\n"
       << "| H_v_Acc(m) | abs(difference of H_v_Vel) / 0.2 s, the subset's own relation; empty on the first two rows |\n"
       << "| Space_Headway(m) | front-to-front distance to the simulated leader; 0 when there is none |\n"
       << "| Time_Headway | Space_Headway / speed (s); 9999.99 when there is no leader or the vehicle stands |\n\n"
       << "Lanes: 1 is the leftmost as in NGSIM; the lane boundaries in local_x are " << bl.str()
       << " m (give these to the subset reader's lane_boundaries_local_x_m; its defaults are the US-101\n"
       << "boundaries, which are close for 3.66 m lanes). Vehicle length and class are not in the format: trucks\n"
       << "(12.0 m) and cars (4.508 m) are mixed as in NGSIM. manifest.json holds the settings, per-episode draws and\n"
       << "provenance (commit, compiler, machine).\n";
  });
}

}  // namespace

// Phases per episode: draws, placement, braking events, warm-up and recording, one file per
// vehicle; then the manifest and the README.
DatasetStats GenerateDataset(const std::string& out_dir, const DatasetOptions& o,
                             const std::function<void(int, int)>& on_episode) {
  o.Validate();
  const auto start = Clock::now();
  namespace fs = std::filesystem;
  fs::create_directories(fs::path(out_dir) / "tracks");
  DatasetStats st;
  HighwayParameters hp;
  hp.lane_count = o.lane_count;
  hp.lane_width_m = o.lane_width_m;
  hp.first_lane_center_y_m = 0.5 * o.lane_width_m;  // the right edge at y = 0
  const Highway highway(hp);
  const double dt = o.time_step_s;
  const int warm_steps = static_cast<int>(std::lround(o.warmup_s / dt));
  const int rec_steps = static_cast<int>(std::lround(o.duration_s / dt));
  nlohmann::json episodes_json = nlohmann::json::array();
  for (int e = 0; e < o.episodes; ++e) {
    SimRandom rng(SimRandom::Derive(o.seed, static_cast<std::uint64_t>(e)));
    const double density = o.density_veh_per_km_lane.Sample(rng);
    const double trucks = o.truck_fraction.Sample(rng);
    const std::vector<AgentState> agents = PlaceAgents(highway, o, density, trucks, rng);
    const std::vector<ScriptedEvent> events = DrawBrakingEvents(agents, o, rng);
    TrafficWorld world(highway, agents, events);
    int episode_changes = 0;
    const std::vector<std::vector<Row>> rows =
        SimulateAndRecord(world, warm_steps, rec_steps, dt, highway.LeftEdgeY(), st, episode_changes);
    for (std::size_t i = 0; i < world.agents().size(); ++i) {
      const long vid = static_cast<long>(e + 1) * kIdsPerEpisode + world.agents()[i].id;
      WriteTrackFile((fs::path(out_dir) / "tracks" / (std::to_string(vid) + ".csv")).string(), vid, e, rows[i], dt);
      ++st.tracks;
      st.rows += static_cast<long>(rows[i].size());
    }
    nlohmann::json contacts = nlohmann::json::array();
    for (const Collision& c : world.collisions())
      contacts.push_back({{"time_s", c.time_s}, {"vehicle_ids", {static_cast<long>(e + 1) * kIdsPerEpisode + c.first_id,
                                                                 static_cast<long>(e + 1) * kIdsPerEpisode + c.second_id}}});
    episodes_json.push_back({{"episode", e}, {"density_veh_per_km_lane", density}, {"truck_fraction", trucks},
                             {"vehicles", world.agents().size()}, {"lane_changes", episode_changes},
                             {"collisions", world.collisions().size()}, {"contacts", contacts}});
    ++st.episodes;
    if (on_episode) on_episode(st.episodes, o.episodes);
  }
  st.wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  std::vector<double> boundaries;
  for (int k = 1; k < o.lane_count; ++k) boundaries.push_back(k * o.lane_width_m);
  const std::string cmd = CommandLine(o, out_dir);
  const nlohmann::json manifest = ManifestJson(o, cmd, boundaries, st, episodes_json);
  WriteFileAtomically((fs::path(out_dir) / "manifest.json").string(), [&](std::ostream& os) { os << manifest.dump(2) << '\n'; });
  WriteReadme(out_dir, o, cmd, boundaries, st);
  return st;
}
}  // namespace safelane
