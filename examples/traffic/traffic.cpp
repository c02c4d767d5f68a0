// Traffic-only closed loop: both paper scenarios (lane-change, emergency-braking) driven by the
// baseline ego controller (IDM speed control, Gipps gap acceptance, pure-pursuit steering) in
// the IDM/MOBIL traffic, the ego integrated by CVODE. Also times the traffic model alone on a
// busy 5-lane road. Prints, per scenario: whether the ego collided, its smallest gap to its
// leader, its final lane, the scripted events as they fired, and the simulation speed (simulated
// seconds per wall second); writes traffic_<scenario>.csv (every vehicle, every 0.1 s) and
// traffic_<scenario>.json (summary with provenance) into the working directory.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "safelane/core/io.hpp"
#include "safelane/sim/episode.hpp"

int main() {
  using namespace safelane;
  for (const std::string name : {"lane-change", "emergency-braking"}) {
    const Scenario scenario = BuiltinScenario(name);
    IdmLaneController controller;
    const EpisodeResult r = RunEpisode(scenario, controller);
    const RecordRow* last_ego = nullptr;
    double min_speed = 1e9;
    for (const RecordRow& row : r.rows)
      if (row.id == kEgoId) {
        last_ego = &row;
        min_speed = std::min(min_speed, row.point.speed_mps);
      }
    std::printf("%s (%s): %s, ego collided: %s, min gap to leader %.2f m, final lane %d, min ego speed %.2f m/s\n",
                name.c_str(), r.controller.c_str(), r.status.c_str(), r.ego_collided ? "yes" : "no", r.min_ego_gap_m,
                last_ego ? last_ego->lane : -1, min_speed);
    for (const EventLogEntry& e : r.events) std::printf("  t = %5.2f s  event %zu: %s\n", e.time_s, e.event_index, e.what.c_str());
    std::printf("  %.1f s simulated in %.3f s wall (%.0fx real time); traffic model alone %.1f ms (%.0fx)\n",
                r.simulated_s, r.wall_s, r.simulated_s / r.wall_s, 1e3 * r.traffic_wall_s,
                r.simulated_s / std::max(r.traffic_wall_s, 1e-9));
    WriteEpisodeCsv("traffic_" + name + ".csv", r);
    WriteFileAtomically("traffic_" + name + ".json",
                        [&](std::ostream& os) { os << EpisodeSummaryText(scenario, r) << '\n'; });
    if (r.ego_collided || !r.completed) return 1;
  }
  // The traffic model alone: 5 lanes x 1 km at 30 veh/km/lane (150 vehicles), 60 s.
  HighwayParameters hp;
  hp.lane_count = 5;
  const Highway road(hp);
  std::vector<AgentState> agents;
  SimRandom rng(7);
  int id = 1;
  for (int lane = 1; lane <= 5; ++lane)
    for (double x = 0.0; x < 1000.0; x += 1000.0 / 30.0) {
      AgentState a;
      a.id = id++;
      a.vehicle = AgentVehicle::For(AgentType::kCar);
      a.driver = DriverDistribution::For(AgentType::kCar).Sample(rng);
      a.x_m = x;
      a.y_m = road.LaneCenterY(lane);
      a.lane = a.from_lane = lane;
      a.speed_mps = IdmEquilibriumSpeed(a.driver.idm, 1000.0 / 30.0 - a.vehicle.geometry.length_m);
      agents.push_back(a);
    }
  TrafficWorld world(road, agents);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < 600; ++k) world.Step(0.1);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  int changes = 0;
  for (const AgentState& a : world.agents()) changes += a.lane_changes;
  std::printf("traffic alone: %zu vehicles, 60 s in %.3f s wall (%.0f simulated s per wall s), %d lane changes, %zu contacts\n",
              world.agents().size(), wall, 60.0 / wall, changes, world.collisions().size());
  return world.collisions().empty() ? 0 : 1;
}
