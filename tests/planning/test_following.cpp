// The decision layer's car-following speed (FollowingSpeed) against hand-computed cases.
#include <catch2/catch.hpp>

#include "safelane/safety/safe_distance_model.hpp"
#include "safelane/planning/lane_change_decision.hpp"

using namespace safelane;

namespace {

constexpr double kExact = 1e-9;  // double arithmetic on speeds of ~20 m/s

VehicleTrack Vehicle(int id, double x_m, double y_m, double speed_mps, double length_m = 4.5) {
  VehicleTrack t;
  t.id = id;
  t.geometry.length_m = length_m;
  for (int k = 0; k <= 10; ++k) {
    TrajectoryPoint p;
    p.t_s = 0.1 * k;
    p.x_m = x_m + speed_mps * p.t_s;
    p.y_m = y_m;
    p.speed_mps = speed_mps;
    t.trajectory.Append(p);
  }
  return t;
}

}  // namespace

TEST_CASE("the following speed asks for what the safe distance to the vehicles ahead allows", "[unit][planning]") {
  const Highway road;  // 3 lanes of 3.75 m; lane 2's centre at y = 0
  const SafeDistanceModel& model = *DefaultSafeDistanceModel();
  VehicleState ego;
  ego.vx_mps = 22.0;
  VehicleGeometry geom;
  geom.length_m = 4.508;
  const double desired = 25.0, T = 5.0;
  const int lane = road.NearestLane(0.0);
  const double y_lane = road.LaneCenterY(lane), y_left = road.LaneCenterY(lane + 1);
  const double d_safe = model.Distance(22.0, 20.0, geom.length_m, 12.0);  // centre to centre
  auto speed = [&](const std::vector<VehicleTrack>& v, double margin = 0.0, int lo = 0, int hi = 0) {
    return FollowingSpeed(0.0, ego, geom, desired, v, road, lo ? lo : lane, hi ? hi : lane, model, T, margin);
  };

  CHECK(speed({}) == desired);
  // A truck at 20 m/s, 5 m beyond the safe distance: 1 m/s more than its speed.
  const VehicleTrack truck = Vehicle(1, d_safe + 5.0, y_lane, 20.0, 12.0);
  CHECK(speed({truck}) == Approx(21.0).margin(kExact));
  // With a time margin of 0.5 s the gap aimed at is 11 m longer: 20 + (5 - 11) / 5.
  CHECK(speed({truck}, 0.5) == Approx(20.0 - 6.0 / T).margin(kExact));
  // Far ahead: the desired speed; much too close: standstill, never a negative speed.
  CHECK(speed({Vehicle(2, d_safe + 200.0, y_lane, 20.0, 12.0)}) == desired);
  CHECK(speed({Vehicle(3, 0.5 * d_safe, y_lane, 0.0, 12.0)}) == 0.0);
  // Behind the ego, or in a lane the MPC may not use: ignored; in a corridor lane: counted.
  CHECK(speed({Vehicle(4, -10.0, y_lane, 10.0)}) == desired);
  const VehicleTrack beside = Vehicle(5, d_safe + 5.0, y_left, 20.0, 12.0);
  CHECK(speed({beside}) == desired);
  CHECK(speed({beside}, 0.0, lane, lane + 1) == Approx(21.0).margin(kExact));
  // Several: the most restrictive.
  CHECK(speed({Vehicle(6, d_safe + 25.0, y_lane, 20.0, 12.0), truck}) == Approx(21.0).margin(kExact));
}
