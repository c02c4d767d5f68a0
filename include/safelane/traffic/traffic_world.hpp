#pragma once
// The multi-lane highway traffic: IDM car following and MOBIL lane changes for every agent,
// lane changes executed along a quintic lateral profile, scripted events, and an ego slot whose
// state is set from outside every step (the ego's plant and controller live elsewhere). Agents
// treat the ego as one more vehicle: they follow it, yield to it and see it in MOBIL.
//
// Lane occupancy: a vehicle occupies every lane its footprint enters by more than
// kLaneIntrusion_m (so a vehicle is seen in two lanes while it crosses a marking). An agent that
// is changing lanes also looks ahead in its target lane from the start of the change.
// Time stepping: the ballistic scheme x += v dt + a dt^2 / 2, v += a dt, with the stop handled
// exactly (Treiber & Kanagaraj, Physica A 419:183-195, 2015). The update is simultaneous: all
// accelerations are computed from the state at t, then all vehicles move. There is no random
// element in a step: the traffic is a deterministic function of its initial state.
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "safelane/core/highway.hpp"
#include "safelane/core/state.hpp"
#include "safelane/core/trajectory.hpp"
#include "safelane/traffic/driver.hpp"
#include "safelane/traffic/lateral_profile.hpp"

namespace safelane {

constexpr int kEgoId = 0;                 ///< the ego's id; agents have ids > 0
constexpr double kLaneIntrusion_m = 0.2;  ///< footprint depth into a lane that counts as occupying it (project choice)

/// Lanes of `highway` that a footprint of width `width_m` centred at `y_m` enters by more than
/// kLaneIntrusion_m (every vehicle, the ego included, is seen in these lanes).
std::vector<int> OccupiedLanes(const Highway& highway, double y_m, double width_m);

/// A scripted change of an agent's behaviour at a given time.
struct ScriptedEvent {
  enum class Kind {
    kBrake,        ///< brake at decel_mps2 for duration_s or until the speed drops to until_speed_mps
    kCutIn,        ///< change into `lane` now, ignoring the safety criterion, over duration_s (0 = the driver's)
    kLaneChange,   ///< change into `lane` as soon as MOBIL's safety criterion holds (incentive ignored)
    kSpeedChange,  ///< set the driver's desired speed to desired_speed_mps
  };
  Kind kind = Kind::kBrake;
  int agent_id = 1;
  double time_s = 0.0;
  double decel_mps2 = 0.0;
  double duration_s = 0.0;
  double until_speed_mps = 0.0;
  int lane = 0;
  double desired_speed_mps = 0.0;
};
const char* ToString(ScriptedEvent::Kind kind);

/// What became of a scripted event.
struct EventLogEntry {
  std::size_t event_index = 0;
  double time_s = 0.0;    ///< when it took effect (or was given up)
  std::string what;       ///< "brake start", "brake end", "lane change start", "skipped: ...", ...
};

/// An agent's full state.
struct AgentState {
  int id = 1;
  AgentType type = AgentType::kCar;
  AgentVehicle vehicle;
  DriverParameters driver;
  double x_m = 0.0;              ///< centre, along the road
  double y_m = 0.0;              ///< centre, lateral
  double speed_mps = 0.0;        ///< along the road
  double accel_mps2 = 0.0;       ///< applied in the last step
  double lateral_speed_mps = 0.0;
  int lane = 1;                  ///< its lane, or the lane it is changing into
  int from_lane = 1;             ///< the lane a change started in (== lane when not changing)
  std::optional<LateralProfile> lane_change;
  double last_change_end_s = -1e9;
  int lane_changes = 0;          ///< completed changes
  // scripted state
  bool braking = false;
  double brake_decel_mps2 = 0.0, brake_end_s = 0.0, brake_until_speed_mps = 0.0;
  std::optional<int> requested_lane;  ///< pending kLaneChange
  std::size_t request_event = 0;

  double heading_rad() const;     ///< atan2(lateral speed, speed)
  TrajectoryPoint Point(double t_s) const;
};

/// The ego as the traffic sees it.
struct EgoSlot {
  VehicleState state;
  double accel_mps2 = 0.0;
  VehicleGeometry geometry;
  double road_speed_mps() const;  ///< velocity component along the road
  TrajectoryPoint Point(double t_s) const;
};

/// First contact of two footprints (oriented rectangles), by safety::BoxesCollide: touching
/// (within kTouchingTolerance_m) counts, as in the collision metrics.
struct Collision {
  double time_s = 0.0;
  int first_id = 0;
  int second_id = 0;
};

/// A vehicle ahead or behind, as seen from another one.
struct Neighbour {
  int id = -1;                  ///< kEgoId for the ego
  double gap_m = kNoLeaderGap;  ///< bumper to bumper (may be negative when footprints overlap)
  double speed_mps = 0.0;
  double x_m = 0.0;
  double length_m = 0.0;
  bool exists() const { return id >= 0; }
};

struct TrafficOptions {
  bool detect_collisions = true;
  void Validate(const std::string& /*prefix*/ = "traffic") const {}
};

class TrafficWorld {
 public:
  TrafficWorld(const Highway& highway, std::vector<AgentState> agents, std::vector<ScriptedEvent> events = {},
               const TrafficOptions& options = {});

  /// Places the ego (or moves it); call every step before Step(). Without it there is no ego.
  void SetEgo(const VehicleState& state, double accel_mps2, const VehicleGeometry& geometry);
  void RemoveEgo() { ego_.reset(); }
  const std::optional<EgoSlot>& ego() const { return ego_; }

  /// Fires due events, computes every agent's acceleration and lane decision from the state at
  /// time(), then advances all agents by dt_s.
  void Step(double dt_s);

  double time_s() const { return time_s_; }
  const Highway& highway() const { return highway_; }
  const std::vector<AgentState>& agents() const { return agents_; }
  const AgentState* FindAgent(int id) const;
  const std::vector<ScriptedEvent>& events() const { return events_; }
  const std::vector<EventLogEntry>& event_log() const { return event_log_; }
  /// Forgets the scripted events whose time has not come (later than time_s()): they will not
  /// fire. Those due now (which the next Step fires) and those already fired are kept. A copy of
  /// the world rolled out after this knows of an event only from its onset
  /// (OracleOptions::events_known_before_onset).
  void DropPendingEvents();
  const std::vector<Collision>& collisions() const { return collisions_; }

  /// Lanes that a footprint of width `width_m` centred at `y_m` occupies (kLaneIntrusion_m rule).
  std::vector<int> OccupiedLanes(double y_m, double width_m) const;
  /// The nearest vehicle (agent or ego) ahead of vehicle `id` in `lane`; others' positions only.
  Neighbour LeaderInLane(int id, int lane) const;
  Neighbour FollowerInLane(int id, int lane) const;
  /// The vehicle that vehicle `id` follows: the nearest ahead over the lanes it occupies (and,
  /// for an agent changing lanes, its target lane).
  Neighbour Leader(int id) const;

 private:
  struct Body {
    int id;
    double x, y, heading, speed, length, width;
    std::vector<int> lanes;
  };
  void RebuildBodies();
  const Body* FindBody(int id) const;
  bool BodyBefore(int body, double x, int id) const;
  void InsertIntoLane(int body, int lane);
  Neighbour Search(int id, double x, int lane, bool ahead) const;
  double AgentAccelerationBehind(const AgentState& a, const Neighbour& leader) const;
  double ModelAcceleration(int id, const Neighbour& leader) const;
  void FireEvents();
  void DecideLaneChange(AgentState& a);
  void StartLaneChange(AgentState& a, int lane, double duration_s);
  bool MobilEvaluate(const AgentState& a, int lane, bool check_incentive, MobilDecision* out) const;
  void DetectCollisions();

  Highway highway_;
  std::vector<AgentState> agents_;
  std::vector<ScriptedEvent> events_;
  std::vector<bool> fired_;
  std::vector<EventLogEntry> event_log_;
  std::vector<Collision> collisions_;
  std::optional<EgoSlot> ego_;
  TrafficOptions options_;
  DriverParameters ego_model_;  ///< how agents model the ego's reactions in MOBIL (a nominal car driver)
  double time_s_ = 0.0;
  std::vector<Body> bodies_;
  std::unordered_map<int, int> body_index_;     ///< id -> index in bodies_ (agents first, same order)
  std::vector<std::vector<int>> lane_members_;  ///< body indices per lane (index 0 unused), sorted by x
};

}  // namespace safelane
