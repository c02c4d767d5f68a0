#pragma once
// A closed-loop episode of a scenario: the traffic (TrafficWorld), the ego plant (EgoPlant,
// CVODE), the ego's observation (Observer) and any EgoController, stepped at the scenario's time
// step (0.1 s: control and traffic at 10 Hz). Per step, at time t:
//   1. the observer samples the world (on its grid) and the scene is built;
//   2. the controller returns the command from the observation at t;
//   3. the traffic advances to t + dt seeing the ego at its state at t, and the plant integrates
//      the command over [t, t + dt]; the ego's new state is then placed in the world.
// Every vehicle's state is recorded at every step; WriteEpisodeCsv writes it as one long table.
#include <functional>
#include <string>
#include <vector>


#include "safelane/sim/controller.hpp"
#include "safelane/sim/ego_plant.hpp"
#include "safelane/sim/observer.hpp"
#include "safelane/traffic/scenario.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

/// One row of the recording: one vehicle at one time.
struct RecordRow {
  double t_s = 0.0;
  int id = 0;            ///< kEgoId for the ego
  std::string kind;      ///< "ego", "car", "truck"
  int lane = 0;          ///< nearest lane centre
  TrajectoryPoint point; ///< position, heading, speed, acceleration
  double steering_rad = 0.0;  ///< the ego's applied steering; 0 for agents
};

struct EpisodeStepInfo {
  double time_s;
  const TrafficWorld* world;
  const EgoPlant* plant;
  const PredictionScene* scene;
  ControlInput command;
};

struct EpisodeOptions {
  ObserverOptions observer;
  EgoPlantOptions plant;          ///< period_s is overridden by the scenario's time_step_s
  bool stop_on_collision = false; ///< end the episode at the ego's first contact
  /// End the episode when the ego's centre leaves the road (beyond a road edge): the traffic
  /// model has no off-road, so nothing after it means anything (docs/reliability.md).
  bool stop_on_leaving_road = true;
  bool record = true;
  /// Called after every step (metrics such as RAI hook in here).
  std::function<void(const EpisodeStepInfo&)> on_step;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("observer", s.observer);
    v("plant", s.plant);
    v("stop_on_collision", s.stop_on_collision);
    v("stop_on_leaving_road", s.stop_on_leaving_road);
    v.Skip("record");     // the caller's choice to keep the time series, not a setting of the experiment
    v.Skip("on_step");    // a hook for code (metrics), not a value
  }
};

struct EpisodeResult {
  std::string scenario;
  std::string controller;
  std::uint64_t seed = 0;
  bool completed = false;          ///< reached duration_s without a plant failure
  std::string status = "ok";       ///< "ok", "collision", or the CVODE message
  /// How the episode ended: "completed" (reached duration_s; collisions are in ego_collided),
  /// "collision" (stopped at the ego's first contact, stop_on_collision), "plant-failure"
  /// (CVODE could not integrate the step: status has its message), "left-road" (the ego's
  /// centre left the road, stop_on_leaving_road).
  std::string termination = "completed";
  bool left_road = false;          ///< the ego's centre was beyond a road edge at some step
  double simulated_s = 0.0;
  double wall_s = 0.0;
  double traffic_wall_s = 0.0;     ///< wall time spent in the traffic model (TrafficWorld::Step)
  double plant_wall_s = 0.0;
  double controller_wall_s = 0.0;
  double min_ego_gap_m = kNoLeaderGap;  ///< smallest bumper-to-bumper gap to the ego's leader
  bool ego_collided = false;
  std::vector<Collision> collisions;
  std::vector<EventLogEntry> events;
  std::vector<RecordRow> rows;
};

EpisodeResult RunEpisode(const Scenario& scenario, EgoController& controller, const EpisodeOptions& options = {});

/// t_s,id,kind,lane,x_m,y_m,heading_rad,speed_mps,accel_mps2,steering_rad (17 significant digits).
void WriteEpisodeCsv(const std::string& path, const EpisodeResult& result);
/// Summary with scenario, controller, status, collisions, events, timings and provenance, as
/// indented JSON text (the JSON itself: src/sim/episode_json.hpp).
std::string EpisodeSummaryText(const Scenario& scenario, const EpisodeResult& result);

}  // namespace safelane
