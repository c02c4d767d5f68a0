#include "safelane/traffic/traffic_world.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <unordered_map>
#include <stdexcept>
#include <utility>

#include "safelane/core/error.hpp"
#include "safelane/safety/collision.hpp"

namespace safelane {

namespace {
constexpr double kEventTimeTolerance_s = 1e-9;  // an event at t fires in the step that starts at t
}  // namespace

const char* ToString(ScriptedEvent::Kind kind) {
  switch (kind) {
    case ScriptedEvent::Kind::kBrake: return "brake";
    case ScriptedEvent::Kind::kCutIn: return "cut_in";
    case ScriptedEvent::Kind::kLaneChange: return "lane_change";
    case ScriptedEvent::Kind::kSpeedChange: return "speed_change";
  }
  return "?";
}

double AgentState::heading_rad() const { return std::atan2(lateral_speed_mps, std::max(speed_mps, 1.0)); }

TrajectoryPoint AgentState::Point(double t_s) const {
  TrajectoryPoint p;
  p.t_s = t_s;
  p.x_m = x_m;
  p.y_m = y_m;
  p.heading_rad = heading_rad();
  p.speed_mps = std::hypot(speed_mps, lateral_speed_mps);
  p.accel_mps2 = accel_mps2;
  return p;
}

double EgoSlot::road_speed_mps() const {
  return state.vx_mps * std::cos(state.heading_rad) - state.vy_mps * std::sin(state.heading_rad);
}

TrajectoryPoint EgoSlot::Point(double t_s) const {
  TrajectoryPoint p;
  p.t_s = t_s;
  p.x_m = state.x_m;
  p.y_m = state.y_m;
  p.heading_rad = state.heading_rad;
  p.speed_mps = state.speed_mps();
  p.accel_mps2 = accel_mps2;
  return p;
}

TrafficWorld::TrafficWorld(const Highway& highway, std::vector<AgentState> agents, std::vector<ScriptedEvent> events,
                           const TrafficOptions& options)
    : highway_(highway), agents_(std::move(agents)), events_(std::move(events)), fired_(events_.size(), false),
      options_(options), ego_model_(DriverDistribution::For(AgentType::kCar).Nominal()) {
  std::set<int> ids;
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    const AgentState& a = agents_[i];
    const std::string prefix = "agents[" + std::to_string(i) + "]";
    if (a.id <= kEgoId) throw InvalidParameter(prefix + ".id", "must be > 0 (0 is the ego)");
    if (!ids.insert(a.id).second) throw InvalidParameter(prefix + ".id", "duplicate id " + std::to_string(a.id));
    if (a.lane < 1 || a.lane > highway_.lane_count())
      throw InvalidParameter(prefix + ".lane", "must be in [1, " + std::to_string(highway_.lane_count()) + "]");
    a.vehicle.Validate(prefix + ".vehicle");
    a.driver.Validate(prefix + ".driver");
    detail::RequireFinite(a.x_m, prefix + ".x_m");
    detail::RequireFinite(a.y_m, prefix + ".y_m");
    detail::RequireNonNegative(a.speed_mps, prefix + ".speed_mps");
  }
  for (std::size_t i = 0; i < events_.size(); ++i)
    if (!ids.count(events_[i].agent_id))
      throw InvalidParameter("events[" + std::to_string(i) + "].agent", "no agent with id " +
                                                                           std::to_string(events_[i].agent_id));
  RebuildBodies();
}

void TrafficWorld::SetEgo(const VehicleState& state, double accel_mps2, const VehicleGeometry& geometry) {
  ego_ = EgoSlot{state, accel_mps2, geometry};
  RebuildBodies();
}

const AgentState* TrafficWorld::FindAgent(int id) const {
  if (id == kEgoId) return nullptr;
  const auto it = body_index_.find(id);  // agents come first in bodies_, in the same order
  return it == body_index_.end() ? nullptr : &agents_[it->second];
}

std::vector<int> OccupiedLanes(const Highway& highway, double y_m, double width_m) {
  std::vector<int> lanes;
  const double half_lane = 0.5 * highway.lane_width_m();
  for (int l = 1; l <= highway.lane_count(); ++l) {
    const double c = highway.LaneCenterY(l);
    // depth of the footprint [y - w/2, y + w/2] inside the lane band [c - W/2, c + W/2]
    const double depth = std::min(y_m + 0.5 * width_m, c + half_lane) - std::max(y_m - 0.5 * width_m, c - half_lane);
    if (depth > std::min(kLaneIntrusion_m, 0.5 * width_m)) lanes.push_back(l);
  }
  return lanes;
}

std::vector<int> TrafficWorld::OccupiedLanes(double y_m, double width_m) const {
  return safelane::OccupiedLanes(highway_, y_m, width_m);
}

void TrafficWorld::RebuildBodies() {
  bodies_.clear();
  bodies_.reserve(agents_.size() + 1);
  for (const AgentState& a : agents_) {
    Body b{a.id, a.x_m, a.y_m, a.heading_rad(), a.speed_mps, a.vehicle.geometry.length_m, a.vehicle.geometry.width_m,
           OccupiedLanes(a.y_m, a.vehicle.geometry.width_m)};
    if (a.lane_change && std::find(b.lanes.begin(), b.lanes.end(), a.lane) == b.lanes.end()) b.lanes.push_back(a.lane);
    bodies_.push_back(std::move(b));
  }
  if (ego_) {
    bodies_.push_back(Body{kEgoId, ego_->state.x_m, ego_->state.y_m, ego_->state.heading_rad, ego_->road_speed_mps(),
                           ego_->geometry.length_m, ego_->geometry.width_m,
                           OccupiedLanes(ego_->state.y_m, ego_->geometry.width_m)});
  }
  body_index_.clear();
  for (std::size_t i = 0; i < bodies_.size(); ++i) body_index_[bodies_[i].id] = static_cast<int>(i);
  lane_members_.assign(highway_.lane_count() + 1, {});
  for (std::size_t i = 0; i < bodies_.size(); ++i)
    for (int l : bodies_[i].lanes) lane_members_[l].push_back(static_cast<int>(i));
  for (auto& m : lane_members_)
    std::sort(m.begin(), m.end(), [&](int a, int b) { return BodyBefore(a, bodies_[b].x, bodies_[b].id); });
}

const TrafficWorld::Body* TrafficWorld::FindBody(int id) const {
  const auto it = body_index_.find(id);
  return it == body_index_.end() ? nullptr : &bodies_[it->second];
}

void TrafficWorld::InsertIntoLane(int body, int lane) {
  std::vector<int>& m = lane_members_[lane];
  const Body& b = bodies_[body];
  const auto it = std::lower_bound(m.begin(), m.end(), 0, [&](int bi, int) { return BodyBefore(bi, b.x, b.id); });
  m.insert(it, body);
}

bool TrafficWorld::BodyBefore(int bi, double x, int id) const {
  const Body& b = bodies_[bi];
  return b.x < x || (b.x == x && b.id < id);
}

// Lane members are sorted by (x, id): the leader is the first member after (x, id), the follower
// the last one before it. Equal positions are ordered by id so the answer is unique.
Neighbour TrafficWorld::Search(int id, double x, int lane, bool ahead) const {
  Neighbour n;
  if (lane < 1 || lane > highway_.lane_count()) return n;
  const Body* self = FindBody(id);
  const double self_len = self ? self->length : 0.0;
  const std::vector<int>& m = lane_members_[lane];
  auto it = std::lower_bound(m.begin(), m.end(), 0, [&](int bi, int) { return BodyBefore(bi, x, id); });
  const Body* found = nullptr;
  if (ahead) {
    while (it != m.end() && bodies_[*it].id == id) ++it;
    if (it != m.end()) found = &bodies_[*it];
  } else {
    while (it != m.begin()) {
      --it;
      if (bodies_[*it].id != id) {
        found = &bodies_[*it];
        break;
      }
    }
  }
  if (!found) return n;
  n.id = found->id;
  n.x_m = found->x;
  n.speed_mps = found->speed;
  n.length_m = found->length;
  n.gap_m = std::abs(found->x - x) - 0.5 * (found->length + self_len);
  return n;
}

Neighbour TrafficWorld::LeaderInLane(int id, int lane) const {
  const Body* b = FindBody(id);
  if (!b) throw std::invalid_argument("TrafficWorld: no vehicle with id " + std::to_string(id));
  return Search(id, b->x, lane, true);
}

Neighbour TrafficWorld::FollowerInLane(int id, int lane) const {
  const Body* b = FindBody(id);
  if (!b) throw std::invalid_argument("TrafficWorld: no vehicle with id " + std::to_string(id));
  return Search(id, b->x, lane, false);
}

Neighbour TrafficWorld::Leader(int id) const {
  const Body* b = FindBody(id);
  if (!b) throw std::invalid_argument("TrafficWorld: no vehicle with id " + std::to_string(id));
  Neighbour best;
  for (int l : b->lanes) {
    const Neighbour n = Search(id, b->x, l, true);
    if (n.exists() && (!best.exists() || n.gap_m < best.gap_m)) best = n;
  }
  return best;
}

double TrafficWorld::ModelAcceleration(int id, const Neighbour& leader) const {
  const double gap = leader.exists() ? leader.gap_m : kNoLeaderGap;
  if (id == kEgoId) {
    const Body* b = FindBody(kEgoId);
    const AgentVehicle car = AgentVehicle::For(AgentType::kCar);
    return std::clamp(IdmAcceleration(ego_model_.idm, b->speed, gap, leader.speed_mps), -car.max_decel_mps2,
                      car.max_accel_mps2);
  }
  const AgentState* a = FindAgent(id);
  return std::clamp(IdmAcceleration(a->driver.idm, a->speed_mps, gap, leader.speed_mps), -a->vehicle.max_decel_mps2,
                    a->vehicle.max_accel_mps2);
}

double TrafficWorld::AgentAccelerationBehind(const AgentState& a, const Neighbour& leader) const {
  double acc = ModelAcceleration(a.id, leader);
  if (a.braking) acc = std::min(acc, -a.brake_decel_mps2);
  return std::max(acc, -a.vehicle.max_decel_mps2);
}

// MOBIL for agent `a` moving into the adjacent lane `lane`, from the current bodies.
bool TrafficWorld::MobilEvaluate(const AgentState& a, int lane, bool check_incentive, MobilDecision* out) const {
  const Neighbour new_leader = Search(a.id, a.x_m, lane, true);
  const Neighbour new_follower = Search(a.id, a.x_m, lane, false);
  // The footprints must not overlap in the target lane, and the new neighbours must not be
  // changing lanes themselves (two changes into one gap, or a swap, would meet: project rule).
  auto changing = [&](const Neighbour& n) {
    const AgentState* o = n.exists() ? FindAgent(n.id) : nullptr;
    return o && o->lane_change.has_value();
  };
  if ((new_leader.exists() && new_leader.gap_m <= 0.0) || (new_follower.exists() && new_follower.gap_m <= 0.0) ||
      changing(new_leader) || changing(new_follower)) {
    if (out) *out = MobilDecision{};
    return false;
  }
  MobilAccelerations acc;
  acc.self_now_mps2 = ModelAcceleration(a.id, Leader(a.id));
  acc.self_after_mps2 = ModelAcceleration(a.id, new_leader);
  if (new_follower.exists()) {
    acc.new_follower_now_mps2 = ModelAcceleration(new_follower.id, Leader(new_follower.id));
    Neighbour me;
    me.id = a.id;
    me.gap_m = new_follower.gap_m;
    me.speed_mps = a.speed_mps;
    acc.new_follower_after_mps2 = ModelAcceleration(new_follower.id, me);
  }
  const Neighbour old_follower = Search(a.id, a.x_m, a.lane, false);
  if (old_follower.exists()) {
    Neighbour me;
    me.id = a.id;
    me.gap_m = old_follower.gap_m;
    me.speed_mps = a.speed_mps;
    acc.old_follower_now_mps2 = ModelAcceleration(old_follower.id, me);
    const Neighbour old_leader = Search(a.id, a.x_m, a.lane, true);
    Neighbour after = old_leader;
    if (old_leader.exists())
      after.gap_m = old_leader.x_m - old_follower.x_m - 0.5 * (old_leader.length_m + old_follower.length_m);
    acc.old_follower_after_mps2 = ModelAcceleration(old_follower.id, after);
  }
  const MobilDecision d =
      EvaluateMobil(a.driver.mobil, acc, lane < a.lane ? LaneChangeDirection::kRight : LaneChangeDirection::kLeft);
  if (out) *out = d;
  return check_incentive ? d.change() : d.safe;
}

void TrafficWorld::StartLaneChange(AgentState& a, int lane, double duration_s) {
  a.from_lane = a.lane;
  a.lane = lane;
  a.lane_change = LateralProfile{time_s_, duration_s, a.y_m, highway_.LaneCenterY(lane)};
  // Later decisions of the same step already see the agent in its target lane.
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    Body& b = bodies_[i];
    if (b.id != a.id) continue;
    if (std::find(b.lanes.begin(), b.lanes.end(), lane) == b.lanes.end()) {
      b.lanes.push_back(lane);
      InsertIntoLane(static_cast<int>(i), lane);
    }
  }
}

void TrafficWorld::DropPendingEvents() {
  // Keep the fired and the due events, in their order; the log's indices follow them.
  std::vector<std::size_t> new_index(events_.size(), events_.size());
  std::vector<ScriptedEvent> kept_events;
  std::vector<bool> kept_fired;
  for (std::size_t k = 0; k < events_.size(); ++k) {
    if (!fired_[k] && events_[k].time_s > time_s_ + kEventTimeTolerance_s) continue;
    new_index[k] = kept_events.size();
    kept_events.push_back(events_[k]);
    kept_fired.push_back(fired_[k]);
  }
  for (EventLogEntry& l : event_log_) l.event_index = new_index[l.event_index];  // logged events were fired: kept
  for (AgentState& a : agents_)
    if (a.requested_lane) a.request_event = new_index[a.request_event];
  events_ = std::move(kept_events);
  fired_ = std::move(kept_fired);
}

void TrafficWorld::FireEvents() {
  for (std::size_t k = 0; k < events_.size(); ++k) {
    if (fired_[k] || events_[k].time_s > time_s_ + kEventTimeTolerance_s) continue;
    fired_[k] = true;
    const ScriptedEvent& e = events_[k];
    AgentState& a = *std::find_if(agents_.begin(), agents_.end(), [&](const AgentState& s) { return s.id == e.agent_id; });
    switch (e.kind) {
      case ScriptedEvent::Kind::kBrake:
        a.braking = true;
        a.brake_decel_mps2 = std::min(e.decel_mps2, a.vehicle.max_decel_mps2);
        a.brake_end_s = time_s_ + e.duration_s;
        a.brake_until_speed_mps = e.until_speed_mps;
        event_log_.push_back({k, time_s_, "brake start"});
        break;
      case ScriptedEvent::Kind::kSpeedChange:
        a.driver.idm.desired_speed_mps = e.desired_speed_mps;
        event_log_.push_back({k, time_s_, "desired speed set"});
        break;
      case ScriptedEvent::Kind::kCutIn:
      case ScriptedEvent::Kind::kLaneChange:
        if (a.lane_change) {
          event_log_.push_back({k, time_s_, "skipped: already changing lanes"});
        } else if (std::abs(e.lane - a.lane) != 1) {
          event_log_.push_back({k, time_s_, "skipped: lane " + std::to_string(e.lane) + " is not next to lane " +
                                                std::to_string(a.lane)});
        } else if (e.kind == ScriptedEvent::Kind::kCutIn) {
          StartLaneChange(a, e.lane, e.duration_s > 0.0 ? e.duration_s : a.driver.lane_change_duration_s);
          event_log_.push_back({k, time_s_, "cut-in start"});
        } else {
          a.requested_lane = e.lane;
          a.request_event = k;
          event_log_.push_back({k, time_s_, "lane change requested"});
        }
        break;
    }
  }
}

void TrafficWorld::DecideLaneChange(AgentState& a) {
  if (a.lane_change) return;
  if (a.requested_lane) {
    if (MobilEvaluate(a, *a.requested_lane, false, nullptr)) {
      const ScriptedEvent& e = events_[a.request_event];
      StartLaneChange(a, *a.requested_lane, e.duration_s > 0.0 ? e.duration_s : a.driver.lane_change_duration_s);
      event_log_.push_back({a.request_event, time_s_, "lane change start"});
      a.requested_lane.reset();
    }
    return;
  }
  if (!a.driver.mobil_enabled || a.braking || time_s_ - a.last_change_end_s < a.driver.min_time_between_changes_s)
    return;
  int best_lane = 0;
  double best_incentive = 0.0;
  for (int lane : {a.lane - 1, a.lane + 1}) {
    if (lane < 1 || lane > highway_.lane_count()) continue;
    MobilDecision d;
    if (MobilEvaluate(a, lane, true, &d) && (best_lane == 0 || d.incentive_mps2 > best_incentive)) {
      best_lane = lane;
      best_incentive = d.incentive_mps2;
    }
  }
  if (best_lane != 0) StartLaneChange(a, best_lane, a.driver.lane_change_duration_s);
}

void TrafficWorld::Step(double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) throw std::invalid_argument("TrafficWorld::Step: dt must be > 0");
  FireEvents();
  // Scripted braking ends by time or speed.
  for (AgentState& a : agents_) {
    if (!a.braking) continue;
    if (time_s_ >= a.brake_end_s - kEventTimeTolerance_s ||
        (a.brake_until_speed_mps > 0.0 && a.speed_mps <= a.brake_until_speed_mps)) {
      a.braking = false;
      for (std::size_t k = 0; k < events_.size(); ++k)
        if (fired_[k] && events_[k].agent_id == a.id && events_[k].kind == ScriptedEvent::Kind::kBrake) {
          bool ended = false;
          for (const auto& l : event_log_) ended |= (l.event_index == k && l.what == "brake end");
          if (!ended) event_log_.push_back({k, time_s_, "brake end"});
        }
    }
  }
  for (AgentState& a : agents_) DecideLaneChange(a);
  std::vector<double> acc(agents_.size());
  for (std::size_t i = 0; i < agents_.size(); ++i) acc[i] = AgentAccelerationBehind(agents_[i], Leader(agents_[i].id));
  const double t1 = time_s_ + dt_s;
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    AgentState& a = agents_[i];
    const double ai = acc[i];
    if (a.speed_mps + ai * dt_s < 0.0) {  // stops within the step (ballistic scheme, exact stop)
      a.x_m += -a.speed_mps * a.speed_mps / (2.0 * ai);
      a.speed_mps = 0.0;
    } else {
      a.x_m += a.speed_mps * dt_s + 0.5 * ai * dt_s * dt_s;
      a.speed_mps += ai * dt_s;
    }
    a.accel_mps2 = ai;
    if (a.lane_change) {
      a.y_m = a.lane_change->Position(t1);
      a.lateral_speed_mps = a.lane_change->Velocity(t1);
      if (a.lane_change->Finished(t1 + kEventTimeTolerance_s)) {
        a.y_m = a.lane_change->end_y_m;
        a.lateral_speed_mps = 0.0;
        a.lane_change.reset();
        a.from_lane = a.lane;
        a.last_change_end_s = t1;
        ++a.lane_changes;
      }
    }
  }
  time_s_ = t1;
  RebuildBodies();
  if (options_.detect_collisions) DetectCollisions();
}

void TrafficWorld::DetectCollisions() {
  std::vector<int> order(bodies_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return bodies_[a].x < bodies_[b].x; });
  for (std::size_t i = 0; i < order.size(); ++i) {
    const Body& p = bodies_[order[i]];
    for (std::size_t j = i + 1; j < order.size(); ++j) {
      const Body& q = bodies_[order[j]];
      // Sorted by x: beyond the sum of the circumscribed radii (and the touching tolerance) no later body can touch p.
      if (q.x - p.x > 0.5 * (std::hypot(p.length, p.width) + std::hypot(q.length, q.width)) + kTouchingTolerance_m)
        break;
      // The metrics' rule (safety/collision.hpp): closed rectangles, so touching is a collision.
      if (!BoxesCollide({p.x, p.y, p.heading, p.length, p.width}, {q.x, q.y, q.heading, q.length, q.width})) continue;
      const int a = std::min(p.id, q.id), b = std::max(p.id, q.id);
      const bool known = std::any_of(collisions_.begin(), collisions_.end(),
                                     [&](const Collision& c) { return c.first_id == a && c.second_id == b; });
      if (!known) collisions_.push_back({time_s_, a, b});
    }
  }
}

}  // namespace safelane
