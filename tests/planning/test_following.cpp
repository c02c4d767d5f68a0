// The decision layer's car following against hand-computed cases: the following speed
// (FollowingSpeed) and the vehicles behind left out of the MPC (LaneChangeDecision::MpcObstacles).
#include <catch2/catch.hpp>
#include <vector>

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

std::vector<int> Ids(const std::vector<VehicleTrack>& v) {
  std::vector<int> ids;
  for (const VehicleTrack& t : v) ids.push_back(t.id);
  return ids;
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

TEST_CASE("a lane-keeping ego leaves the vehicles behind it in its lane to their drivers", "[unit][planning]") {
  const Highway road;  // 3 lanes of 3.75 m; lane 2's centre at y = 0
  const int lane = road.NearestLane(0.0);
  const double y = road.LaneCenterY(lane), y_left = road.LaneCenterY(lane + 1), y_right = road.LaneCenterY(lane - 1);
  DecisionInput in;
  in.ego.x_m = 100.0;
  in.ego.y_m = y;
  in.ego.vx_mps = 20.0;
  in.ego_geometry.length_m = 4.508;
  in.ego_geometry.width_m = 1.61;
  in.target_lane = lane;  // nothing to change: the decision keeps the lane
  in.desired_speed_mps = 20.0;
  const std::vector<VehicleTrack> traffic = {
      Vehicle(1, 80.0, y, 22.0),         // the follower in the ego's lane
      Vehicle(2, 130.0, y, 18.0),        // the leader
      Vehicle(3, 90.0, y_left, 25.0),    // behind, in the lane to the left
      Vehicle(4, 95.0, y_right, 21.0),   // behind, in the lane to the right
      Vehicle(5, 99.9, y + 0.5, 20.0)};  // its centre just behind the ego's, in the lane: a follower too

  for (const bool ignore : {true, false}) {
    LaneChangeDecisionOptions o;
    o.ignore_followers_in_lane = ignore;
    LaneChangeDecision decision(o, LaneChangePlannerParameters{}, road, 4.0);
    const DecisionRecord r = decision.Decide(in, traffic);
    REQUIRE(r.decision == "keep-lane");
    REQUIRE(decision.manoeuvre() == nullptr);
    int ignored = -1;
    const std::vector<VehicleTrack> kept = decision.MpcObstacles(in, traffic, ignored);
    if (ignore) {
      CHECK(Ids(kept) == std::vector<int>{2, 3, 4});
      CHECK(ignored == 2);
    } else {
      CHECK(Ids(kept) == std::vector<int>{1, 2, 3, 4, 5});
      CHECK(ignored == 0);
    }
  }
}

TEST_CASE("the decision layer's planner switch: the learned planner's plan or the cubic's", "[unit][planning]") {
  const Highway road;  // 3 lanes of 3.75 m; lane 2's centre at y = 0
  DecisionInput in;
  in.ego.x_m = 100.0;
  in.ego.vx_mps = 25.0;
  in.ego_geometry.length_m = 4.508;
  in.ego_geometry.width_m = 1.61;
  in.target_lane = 3;
  in.desired_speed_mps = 25.0;
  for (const LaneChangePlannerKind kind : {LaneChangePlannerKind::kCubic, LaneChangePlannerKind::kLstm}) {
    INFO(ToString(kind));
    LaneChangeDecisionOptions o;
    o.lane_change_planner = kind;
    LaneChangeDecision decision(o, LaneChangePlannerParameters{}, road, 4.0);
    // A free road: the change starts at once.
    const DecisionRecord r = decision.Decide(in, {});
    REQUIRE(r.decision == "changing");
    REQUIRE(decision.manoeuvre() != nullptr);
    const bool learned = dynamic_cast<const LearnedLaneChangeReference*>(decision.manoeuvre()) != nullptr;
    CHECK(learned == (kind == LaneChangePlannerKind::kLstm));
    CHECK(r.plan_outcome == (kind == LaneChangePlannerKind::kLstm ? "learned" : ""));
    // Either plan ends in the target lane's centre.
    CHECK(decision.manoeuvre()->Sample(decision.manoeuvre()->lane_change_end_time_s() + 1.0).y_m ==
          Approx(road.LaneCenterY(3)).margin(1e-9));
    CHECK(decision.lc_planner_model_file().empty() == (kind == LaneChangePlannerKind::kCubic));
  }
  // A target-lane car 15 m ahead at 20 m/s: the learned plan fails the check, no delay helps
  // within the window and the cubic rejects the gap too: no change now.
  LaneChangeDecisionOptions o;
  o.lane_change_planner = LaneChangePlannerKind::kLstm;
  LaneChangeDecision decision(o, LaneChangePlannerParameters{}, road, 4.0);
  const DecisionRecord r = decision.Decide(in, {Vehicle(7, 115.0, road.LaneCenterY(3), 20.0)});
  CHECK(r.decision == "waiting-for-gap");
  CHECK(decision.manoeuvre() == nullptr);
  CHECK(r.plan_outcome != "learned");
  // A model that does not exist is named.
  o.lc_planner_model = "no-such-planner";
  CHECK_THROWS_WITH(LaneChangeDecision(o, LaneChangePlannerParameters{}, road, 4.0),
                    Catch::Contains("lc_planner_model") && Catch::Contains("no-such-planner"));
}

TEST_CASE("the learned planner's situation window holds the target lane's leader and follower", "[unit][planning]") {
  const Highway road;  // lane 1 right (y = -3.75), lane 2 (y = 0), lane 3 left (y = 3.75)
  DecisionInput in;
  in.ego.x_m = 100.0;
  in.ego.vx_mps = 25.0;
  in.ego_geometry.length_m = 4.5;
  in.target_lane = 2;  // keep the lane: only the recorded past is looked at
  in.desired_speed_mps = 25.0;
  LaneChangeDecisionOptions o;
  o.lane_change_planner = LaneChangePlannerKind::kLstm;
  LaneChangeDecision decision(o, LaneChangePlannerParameters{}, road, 4.0);
  decision.Decide(in, {Vehicle(1, 140.0, road.LaneCenterY(3), 27.0), Vehicle(2, 80.0, road.LaneCenterY(3), 24.0),
                       Vehicle(3, 190.0, road.LaneCenterY(3), 25.0), Vehicle(4, 130.0, road.LaneCenterY(1), 22.0),
                       Vehicle(5, 120.0, road.LaneCenterY(2), 25.0, 12.0)});
  const LaneChangeExample left = decision.Situation(0.0, road.LaneCenterY(3));
  const int last = left.window_steps() - 1;
  // Front to front (equal lengths: the centres' distance); the nearest of each lane and side.
  CHECK(left.Feature(last, kLcTargetLeaderPresent) == 1.0);
  CHECK(left.Feature(last, kLcTargetLeaderGap) == Approx(40.0).margin(1e-9));
  CHECK(left.Feature(last, kLcTargetLeaderRelativeSpeed) == Approx(2.0).margin(1e-9));
  CHECK(left.Feature(last, kLcTargetFollowerPresent) == 1.0);
  CHECK(left.Feature(last, kLcTargetFollowerGap) == Approx(20.0).margin(1e-9));
  CHECK(left.Feature(last, kLcTargetFollowerRelativeSpeed) == Approx(-1.0).margin(1e-9));
  // The own lane's leader, a 12 m truck: its front is 20 + 3.75 m ahead of the ego's.
  CHECK(left.Feature(last, kLcLeaderGap) == Approx(23.75).margin(1e-9));
  const LaneChangeExample right = decision.Situation(0.0, road.LaneCenterY(1));
  CHECK(right.Feature(last, kLcTargetLeaderGap) == Approx(30.0).margin(1e-9));
  CHECK(right.Feature(last, kLcTargetLeaderRelativeSpeed) == Approx(-3.0).margin(1e-9));
  CHECK(right.Feature(last, kLcTargetFollowerPresent) == 0.0);
  CHECK(right.Feature(last, kLcTargetFollowerGap) == kLcMaxGap_m);
}
