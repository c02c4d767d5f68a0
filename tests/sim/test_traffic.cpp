// The traffic world: car following, MOBIL lane changes in context, scripted events at their
// time, the ego seen as a vehicle, collision detection.
#include <catch2/catch.hpp>
#include <cmath>
#include <utility>

#include "safelane/safety/collision.hpp"
#include "safelane/traffic/traffic_world.hpp"

using namespace safelane;

namespace {
constexpr double kDt = 0.1;
// Ballistic updates of polynomials are exact up to rounding: 1e-9 m over a few hundred steps.
constexpr double kExact = 1e-9;

AgentState Car(int id, int lane, double x, double v, const Highway& h) {
  AgentState a;
  a.id = id;
  a.vehicle = AgentVehicle::For(AgentType::kCar);
  a.driver.idm.desired_speed_mps = v;
  a.x_m = x;
  a.y_m = h.LaneCenterY(lane);
  a.speed_mps = v;
  a.lane = a.from_lane = lane;
  return a;
}
}  // namespace

TEST_CASE("A free agent accelerates as IDM says, integrated ballistically", "[unit][sim]") {
  const Highway h;
  AgentState a = Car(1, 2, 0.0, 10.0, h);
  a.driver.idm.desired_speed_mps = 30.0;
  TrafficWorld w(h, {a});
  const double acc = IdmAcceleration(a.driver.idm, 10.0, kNoLeaderGap, 0.0);
  w.Step(kDt);
  CHECK(w.agents()[0].accel_mps2 == Approx(acc).epsilon(1e-12));
  CHECK(w.agents()[0].x_m == Approx(10.0 * kDt + 0.5 * acc * kDt * kDt).margin(kExact));
  CHECK(w.agents()[0].speed_mps == Approx(10.0 + acc * kDt).margin(kExact));
  CHECK(w.time_s() == Approx(kDt));
}

TEST_CASE("A braking agent stops exactly and does not reverse", "[unit][sim]") {
  const Highway h;
  AgentState a = Car(1, 2, 0.0, 2.0, h);
  ScriptedEvent e;
  e.kind = ScriptedEvent::Kind::kBrake;
  e.agent_id = 1;
  e.time_s = 0.0;
  e.decel_mps2 = 5.0;
  e.duration_s = 10.0;
  TrafficWorld w(h, {a}, {e});
  for (int k = 0; k < 20; ++k) w.Step(kDt);
  CHECK(w.agents()[0].speed_mps == 0.0);
  CHECK(w.agents()[0].x_m == Approx(2.0 * 2.0 / (2.0 * 5.0)).margin(kExact));  // v^2 / (2 b) = 0.4 m
}

TEST_CASE("Leaders and followers over lanes, with the ego as a vehicle", "[unit][sim]") {
  const Highway h;  // 3 lanes, lane 2 at y = 0
  TrafficWorld w(h, {Car(1, 2, 50.0, 20.0, h), Car(2, 2, -30.0, 20.0, h), Car(3, 3, 10.0, 20.0, h)});
  VehicleState ego;
  ego.vx_mps = 20.0;
  w.SetEgo(ego, 0.0, VehicleGeometry{});
  const double len = VehicleGeometry{}.length_m;
  Neighbour l = w.Leader(kEgoId);
  REQUIRE(l.exists());
  CHECK(l.id == 1);
  CHECK(l.gap_m == Approx(50.0 - len).margin(kExact));
  CHECK(w.Leader(2).id == kEgoId);  // agent 2 follows the ego
  CHECK(w.FollowerInLane(kEgoId, 3).id == -1);
  CHECK(w.LeaderInLane(kEgoId, 3).id == 3);
  // The ego half-way into lane 3: it is seen there, so agent 3's follower search in lane 3 finds it.
  ego.y_m = 0.5 * h.lane_width_m();
  w.SetEgo(ego, 0.0, VehicleGeometry{});
  CHECK(w.FollowerInLane(3, 3).id == kEgoId);
  const auto lanes = w.OccupiedLanes(ego.y_m, VehicleGeometry{}.width_m);
  CHECK(lanes == std::vector<int>{2, 3});
}

TEST_CASE("An agent behind a slow truck overtakes by MOBIL, and does not when the gap is unsafe", "[unit][sim]") {
  const Highway h;
  AgentState truck;
  truck.id = 1;
  truck.type = AgentType::kTruck;
  truck.vehicle = AgentVehicle::For(AgentType::kTruck);
  truck.driver.idm.desired_speed_mps = 20.0;
  truck.driver.mobil_enabled = false;
  truck.x_m = 40.0;
  truck.y_m = h.LaneCenterY(1);
  truck.speed_mps = 20.0;
  truck.lane = truck.from_lane = 1;
  AgentState car = Car(2, 1, 0.0, 28.0, h);
  car.driver.idm.desired_speed_mps = 30.0;
  SECTION("free left lane: the car moves to lane 2 at once") {
    TrafficWorld w(h, {truck, car});
    w.Step(kDt);
    REQUIRE(w.agents()[1].lane_change.has_value());
    CHECK(w.agents()[1].lane == 2);
    for (int k = 0; k < 60; ++k) w.Step(kDt);
    CHECK(w.agents()[1].lane_changes == 1);
    CHECK(w.agents()[1].y_m == h.LaneCenterY(2));
    CHECK(w.collisions().empty());
  }
  SECTION("a fast car right behind in lane 2: the change would force it to brake hard, so none") {
    AgentState blocker = Car(3, 2, -8.0, 30.0, h);
    blocker.driver.mobil_enabled = false;
    TrafficWorld w(h, {truck, car, blocker});
    w.Step(kDt);
    CHECK_FALSE(w.agents()[1].lane_change.has_value());
  }
}

TEST_CASE("Scripted events fire at their time", "[unit][sim]") {
  const Highway h;
  AgentState a = Car(1, 2, 0.0, 25.0, h);
  a.driver.mobil_enabled = false;
  ScriptedEvent brake;
  brake.kind = ScriptedEvent::Kind::kBrake;
  brake.agent_id = 1;
  brake.time_s = 1.0;
  brake.decel_mps2 = 4.0;
  brake.duration_s = 1.0;
  ScriptedEvent cut;
  cut.kind = ScriptedEvent::Kind::kCutIn;
  cut.agent_id = 1;
  cut.time_s = 3.0;
  cut.lane = 3;
  cut.duration_s = 2.0;
  ScriptedEvent speed;
  speed.kind = ScriptedEvent::Kind::kSpeedChange;
  speed.agent_id = 1;
  speed.time_s = 0.5;
  speed.desired_speed_mps = 20.0;
  TrafficWorld w(h, {a}, {brake, cut, speed});
  double v_before_brake = 0.0;
  for (int k = 0; k < 60; ++k) {
    const double t = w.time_s();
    const double v = w.agents()[0].speed_mps;
    w.Step(kDt);
    const AgentState& s = w.agents()[0];
    if (std::abs(t - 0.9) < 1e-6) v_before_brake = s.speed_mps;
    if (t > 0.95 && t < 1.95) CHECK(s.accel_mps2 <= -4.0);  // braking from the step that starts at 1.0 s
    if (t < 0.45) CHECK(s.driver.idm.desired_speed_mps == 25.0);
    if (t > 0.55) CHECK(s.driver.idm.desired_speed_mps == 20.0);
    if (t < 2.95) CHECK_FALSE(s.lane_change.has_value());
    if (t > 3.05 && t < 4.85) CHECK(s.lane_change.has_value());
    (void)v;
  }
  CHECK(v_before_brake > 0.0);
  CHECK(w.agents()[0].lane == 3);
  CHECK(w.agents()[0].y_m == h.LaneCenterY(3));
  REQUIRE(w.event_log().size() >= 4);
  CHECK(w.event_log()[0].what == "desired speed set");
  CHECK(w.event_log()[0].time_s == Approx(0.5));
  CHECK(w.event_log()[1].what == "brake start");
  CHECK(w.event_log()[1].time_s == Approx(1.0));
  CHECK(w.event_log()[2].what == "brake end");
  CHECK(w.event_log()[2].time_s == Approx(2.0));
  CHECK(w.event_log()[3].what == "cut-in start");
  CHECK(w.event_log()[3].time_s == Approx(3.0));
}

TEST_CASE("A scripted lane change waits for a safe gap but a cut-in does not", "[unit][sim]") {
  const Highway h;
  AgentState a = Car(1, 2, 0.0, 25.0, h);
  a.driver.mobil_enabled = false;
  AgentState b = Car(2, 3, -6.0, 25.0, h);  // alongside-behind in lane 3: unsafe
  b.driver.mobil_enabled = false;
  ScriptedEvent e;
  e.agent_id = 1;
  e.time_s = 0.0;
  e.lane = 3;
  SECTION("lane_change stays pending") {
    e.kind = ScriptedEvent::Kind::kLaneChange;
    TrafficWorld w(h, {a, b}, {e});
    for (int k = 0; k < 10; ++k) w.Step(kDt);
    CHECK_FALSE(w.agents()[0].lane_change.has_value());
    CHECK(w.agents()[0].requested_lane.has_value());
  }
  SECTION("cut_in goes, and the car behind reacts and the contact is detected if it happens") {
    e.kind = ScriptedEvent::Kind::kCutIn;
    TrafficWorld w(h, {a, b}, {e});
    w.Step(kDt);
    CHECK(w.agents()[0].lane_change.has_value());
    CHECK(w.Leader(2).id == 1);  // the follower in lane 3 now follows the cutting car
  }
}

TEST_CASE("Overlapping footprints are reported once as a collision", "[unit][sim]") {
  const Highway h;
  AgentState a = Car(1, 2, 0.0, 10.0, h);
  a.driver.mobil_enabled = false;
  TrafficWorld w(h, {a});
  VehicleState ego;
  ego.x_m = 6.0;  // 6 m ahead, 4.5 m cars: 1.5 m apart
  ego.vx_mps = 0.0;
  w.SetEgo(ego, 0.0, VehicleGeometry{});
  for (int k = 0; k < 30; ++k) {
    w.Step(kDt);
    w.SetEgo(ego, 0.0, VehicleGeometry{});
  }
  // IDM brakes hard but at 10 m/s within 1.5 m it cannot stop (limit 11.5 m/s^2: 4.3 m).
  REQUIRE(w.collisions().size() == 1);
  CHECK(w.collisions()[0].first_id == kEgoId);
  CHECK(w.collisions()[0].second_id == 1);
}

TEST_CASE("The world and the collision metric agree that touching is a collision", "[unit][sim]") {
  // Bumper to bumper at heading 0 with lengths and positions exact in binary: the projections
  // meet exactly, so the outcome is decided by the touching rule alone.
  const Highway h;
  const VehicleGeometry g{4.0, 1.8};
  const auto [gap_m, collides] = GENERATE(std::make_pair(0.0, true), std::make_pair(-0.25, true),
                                          std::make_pair(0.001, false));
  CAPTURE(gap_m);
  AgentState a = Car(1, 2, 0.0, 10.0, h);
  a.speed_mps = 0.0;  // standing, and held there by IDM behind the ego
  a.driver.mobil_enabled = false;
  a.vehicle.geometry = g;
  TrafficWorld w(h, {a});
  VehicleState ego;
  ego.x_m = g.length_m + gap_m;
  ego.y_m = h.LaneCenterY(2);
  ego.vx_mps = 0.0;
  w.SetEgo(ego, 0.0, g);
  w.Step(kDt);
  REQUIRE(w.agents()[0].x_m == 0.0);
  CHECK(w.collisions().size() == (collides ? 1u : 0u));

  const double t = w.time_s();
  const Trajectory ego_path({{t, ego.x_m, ego.y_m, 0.0, 0.0, 0.0}});
  const VehicleTrack other{1, g, Trajectory({w.agents()[0].Point(t)})};
  const CollisionCheck metric = FirstCollision(ego_path, g, {other}, {t});
  CHECK(metric.collided == collides);
  CHECK(BoxesCollide(FootprintAt(ego_path[0], g), FootprintAt(other.trajectory[0], g)) == collides);
}

TEST_CASE("The world rejects bad agents and events by name", "[unit][sim]") {
  const Highway h;
  CHECK_THROWS_WITH(TrafficWorld(h, {Car(0, 2, 0.0, 10.0, h)}), Catch::Contains("agents[0].id"));
  CHECK_THROWS_WITH(TrafficWorld(h, {Car(1, 2, 0.0, 10.0, h), Car(1, 1, 0.0, 10.0, h)}), Catch::Contains("duplicate"));
  ScriptedEvent e;
  e.agent_id = 9;
  CHECK_THROWS_WITH(TrafficWorld(h, {Car(1, 2, 0.0, 10.0, h)}, {e}), Catch::Contains("events[0].agent"));
}

TEST_CASE("Agents count the ego in MOBIL: no change into the ego's lane right in front of it", "[unit][sim]") {
  const Highway h;
  // An agent in lane 3 stuck behind a slow car; lane 2 is free except for the ego.
  AgentState slow = Car(1, 3, 40.0, 15.0, h);
  slow.driver.mobil_enabled = false;
  AgentState a = Car(2, 3, 5.0, 25.0, h);
  a.driver.idm.desired_speed_mps = 30.0;
  VehicleState ego;
  ego.vx_mps = 30.0;
  SECTION("ego far behind: the agent changes into lane 2") {
    TrafficWorld w(h, {slow, a});
    ego.x_m = -150.0;
    w.SetEgo(ego, 0.0, VehicleGeometry{});
    w.Step(kDt);
    CHECK(w.agents()[1].lane_change.has_value());
  }
  SECTION("ego 3 m behind the agent's rear in lane 2 at 30 m/s: unsafe for the ego, no change") {
    TrafficWorld w(h, {slow, a});
    ego.x_m = 5.0 - 4.508 - 3.0;
    w.SetEgo(ego, 0.0, VehicleGeometry{});
    w.Step(kDt);
    CHECK_FALSE(w.agents()[1].lane_change.has_value());
  }
}
