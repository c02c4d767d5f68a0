#include "sim/episode_json.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "safelane/core/io.hpp"
#include "core/provenance_json.hpp"
#include "traffic/scenario_json.hpp"
#include "safelane/prediction/nn.hpp"

namespace safelane {

namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

// `t` is the episode's grid time k dt (the world's own clock accumulates rounding).
void Record(const TrafficWorld& world, const EgoPlant& plant, double t, std::vector<RecordRow>& rows) {
  const Highway& h = world.highway();
  RecordRow e;
  e.t_s = t;
  e.id = kEgoId;
  e.kind = "ego";
  e.lane = h.NearestLane(plant.state().y_m);
  e.point = world.ego()->Point(t);
  e.steering_rad = plant.last_input().steering_rad;
  rows.push_back(e);
  for (const AgentState& a : world.agents()) {
    RecordRow r;
    r.t_s = t;
    r.id = a.id;
    r.kind = ToString(a.type);
    r.lane = h.NearestLane(a.y_m);
    r.point = a.Point(t);
    rows.push_back(r);
  }
}
}  // namespace

EpisodeResult RunEpisode(const Scenario& scenario, EgoController& controller, const EpisodeOptions& options) {
  const auto start = Clock::now();
  scenario.Validate();
  EpisodeResult res;
  res.scenario = scenario.name;
  res.controller = controller.name();
  res.seed = scenario.seed;
  const double dt = scenario.time_step_s;
  const int steps = static_cast<int>(std::lround(scenario.duration_s / dt));
  EgoPlantOptions plant_opt = options.plant;
  plant_opt.period_s = dt;
  const VehicleParameters vehicle = scenario.EgoVehicle();
  EgoPlant plant(vehicle, scenario.EgoInitialState(), plant_opt);
  TrafficWorld world = MakeTrafficWorld(scenario);
  Observer observer(options.observer);
  controller.Reset();
  if (options.record) {
    res.rows.reserve(static_cast<std::size_t>(steps + 1) * (scenario.agents.size() + 1));
    Record(world, plant, 0.0, res.rows);
  }
  res.completed = true;
  for (int k = 0; k < steps; ++k) {
    // Time from the step count, not by accumulation: the same grid as the observer's.
    const double t = k * dt;
    observer.Observe(world);
    const PredictionScene scene = observer.Scene(world);
    EgoObservation obs;
    obs.time_s = t;
    obs.ego = plant.state();
    obs.last_input = plant.last_input();
    obs.target_lane = scenario.TargetLaneAt(t);
    obs.desired_speed_mps = scenario.ego.desired_speed_mps;
    obs.period_s = dt;
    obs.scene = &scene;
    obs.world = &world;
    obs.vehicle = &vehicle;
    const auto c0 = Clock::now();
    const ControlInput command = controller.Step(obs);
    const auto c1 = Clock::now();
    world.Step(dt);
    const auto c2 = Clock::now();
    const PlantStepResult pr = plant.Step(command);
    const auto c3 = Clock::now();
    res.controller_wall_s += Seconds(c1 - c0);
    res.traffic_wall_s += Seconds(c2 - c1);
    res.plant_wall_s += Seconds(c3 - c2);
    world.SetEgo(plant.state(), plant.accel_mps2(), vehicle.geometry);
    res.simulated_s = world.time_s();
    const Neighbour lead = world.Leader(kEgoId);
    if (lead.exists()) res.min_ego_gap_m = std::min(res.min_ego_gap_m, lead.gap_m);
    if (options.record) Record(world, plant, (k + 1) * dt, res.rows);
    if (options.on_step) options.on_step(EpisodeStepInfo{world.time_s(), &world, &plant, &scene, pr.applied});
    if (!pr.ok) {
      res.completed = false;
      res.status = "plant: " + pr.message;
      res.termination = "plant-failure";
      break;
    }
    if (!res.left_road && !world.highway().OnRoad(plant.state().y_m)) {
      res.left_road = true;
      char buf[160];
      std::snprintf(buf, sizeof buf, "left the road at t = %.2f s (y = %.3f m, road edges %.3f .. %.3f m)", (k + 1) * dt,
                    plant.state().y_m, world.highway().RightEdgeY(), world.highway().LeftEdgeY());
      res.status = buf;
      if (options.stop_on_leaving_road) {
        res.completed = false;
        res.termination = "left-road";
        break;
      }
    }
    bool ego_hit = false;
    for (const Collision& c : world.collisions()) ego_hit |= c.first_id == kEgoId;
    if (ego_hit && !res.ego_collided) {
      res.ego_collided = true;
      res.status = "collision";
      if (options.stop_on_collision) {
        res.completed = false;
        res.termination = "collision";
        break;
      }
    }
  }
  res.collisions = world.collisions();
  res.events = world.event_log();
  res.wall_s = Seconds(Clock::now() - start);
  return res;
}

void WriteEpisodeCsv(const std::string& path, const EpisodeResult& r) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << "t_s,id,kind,lane,x_m,y_m,heading_rad,speed_mps,accel_mps2,steering_rad\n";
    char buf[320];
    for (const RecordRow& row : r.rows) {
      std::snprintf(buf, sizeof buf, "%.17g,%d,%s,%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", row.t_s, row.id,
                    row.kind.c_str(), row.lane, row.point.x_m, row.point.y_m, row.point.heading_rad, row.point.speed_mps,
                    row.point.accel_mps2, row.steering_rad);
      os << buf;
    }
  });
}

nlohmann::json EpisodeSummaryJson(const Scenario& scenario, const EpisodeResult& r) {
  using nlohmann::json;
  json collisions = json::array();
  for (const Collision& c : r.collisions) collisions.push_back({{"time_s", c.time_s}, {"ids", {c.first_id, c.second_id}}});
  json events = json::array();
  for (const EventLogEntry& e : r.events)
    events.push_back({{"event", e.event_index}, {"time_s", e.time_s}, {"what", e.what}});
  return {{"scenario", ScenarioToJson(scenario)},
          {"scenario_source", scenario.source},
          // member and seed: null for the base scenario, the member index and its seed otherwise
          {"member", scenario.member ? json(*scenario.member) : json(nullptr)},
          {"seed", scenario.member ? json(r.seed) : json(nullptr)},
          {"controller", r.controller},
          {"completed", r.completed},
          {"status", r.status},
          {"termination", r.termination},
          {"left_road", r.left_road},
          {"ego_collided", r.ego_collided},
          {"min_ego_gap_m", std::isfinite(r.min_ego_gap_m) ? json(r.min_ego_gap_m) : json(nullptr)},
          {"collisions", collisions},
          {"events", events},
          {"timing", {{"simulated_s", r.simulated_s}, {"wall_s", r.wall_s}, {"traffic_wall_s", r.traffic_wall_s},
                      {"plant_wall_s", r.plant_wall_s}, {"controller_wall_s", r.controller_wall_s},
                      {"real_time_factor", r.wall_s > 0 ? r.simulated_s / r.wall_s : 0.0}}},
          {"provenance", ToJson(CurrentProvenance(nn::simd::InferenceKernelDescription()))}};
}

}  // namespace safelane

namespace safelane {

std::string EpisodeSummaryText(const Scenario& scenario, const EpisodeResult& result) {
  return EpisodeSummaryJson(scenario, result).dump(2);
}

}  // namespace safelane
