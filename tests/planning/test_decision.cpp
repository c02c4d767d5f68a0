// The decision layer's choice of the vehicles the MPC keeps out of (LaneChangeDecision::
// MpcObstacles) on hand-made scenes.
#include <catch2/catch.hpp>
#include <algorithm>
#include <vector>

#include "safelane/planning/lane_change_decision.hpp"

using namespace safelane;

namespace {

VehicleTrack Vehicle(int id, double x_m, double y_m, double speed_mps) {
  VehicleTrack t;
  t.id = id;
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
