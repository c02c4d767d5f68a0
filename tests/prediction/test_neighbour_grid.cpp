// The neighbour context (neighbour_grid.hpp) on hand-made scenes: a slot filled with the
// neighbour's history, empty slots, a neighbour observed for part of the history, the ego as a
// neighbour, and the lanes beyond the road edge.
#include <catch2/catch.hpp>

#include <cmath>

#include "safelane/prediction/neighbour_grid.hpp"

using namespace safelane;

namespace {

constexpr double kExact = 1e-5;  // float storage of metre-scale differences
constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;

// Three lanes of 3.5 m, lane 1's centre at y = -3.5 (lane 2 at 0, lane 3 at +3.5).
Highway ThreeLanes() {
  HighwayParameters p;
  p.lane_count = 3;
  p.lane_width_m = 3.5;
  p.first_lane_center_y_m = -3.5;
  return Highway(p);
}

// A vehicle at constant speed along x in lateral position y, sampled every 0.2 s up to t = 0.
AgentHistory Straight(int id, double x0, double y, double speed, int samples = 16) {
  AgentHistory a;
  a.id = id;
  for (int k = samples - 1; k >= 0; --k) {
    HistorySample s;
    s.state.t_s = -0.2 * k;
    s.state.x_m = x0 - speed * 0.2 * k;
    s.state.y_m = y;
    s.state.speed_mps = speed;
    a.samples.push_back(s);
  }
  return a;
}

std::vector<float> SlotsOf(const PredictionScene& scene, std::size_t target, const NeighbourGridOptions& o = {}) {
  std::vector<float> f(16 * S * G);
  SceneNeighbours(scene, 16, 0.2).Features(target, scene.highway, o, f.data());
  return f;
}
float At(const std::vector<float>& f, int step, NeighbourSlot s, int feature) {
  return f[(step * S + static_cast<int>(s)) * G + feature];
}
bool SlotEmpty(const std::vector<float>& f, NeighbourSlot s) {
  for (int k = 0; k < 16; ++k)
    for (int g = 0; g < G; ++g)
      if (At(f, k, s, g) != 0.0f) return false;
  return true;
}

}  // namespace

TEST_CASE("Neighbour slots: the nearest leader and follower per lane, their history, empty slots", "[unit][prediction]") {
  PredictionScene scene;
  scene.highway = ThreeLanes();
  scene.agents.push_back(Straight(1, 100.0, 0.0, 20.0));   // the target, lane 2
  scene.agents.push_back(Straight(2, 130.0, 0.2, 18.0));   // own-lane leader, 30 m ahead
  scene.agents.push_back(Straight(3, 160.0, -0.1, 25.0));  // further ahead in the own lane: not the leader
  scene.agents.push_back(Straight(4, 80.0, 3.4, 22.0));    // left follower, 20 m behind
  scene.agents.push_back(Straight(5, 260.0, -3.5, 20.0));  // right lane but 160 m ahead: beyond 100 m
  const std::vector<float> f = SlotsOf(scene, 0);
  for (int k = 0; k < 16; ++k) {
    const double tau = -0.2 * (15 - k);  // relative positions change with the speed difference
    CHECK(At(f, k, NeighbourSlot::kLeader, 0) == 1.0f);
    CHECK(At(f, k, NeighbourSlot::kLeader, 1) == Approx(30.0 + (18.0 - 20.0) * tau).margin(kExact));
    CHECK(At(f, k, NeighbourSlot::kLeader, 2) == Approx(0.2).margin(kExact));
    CHECK(At(f, k, NeighbourSlot::kLeader, 3) == Approx(-2.0).margin(kExact));
    CHECK(At(f, k, NeighbourSlot::kLeftFollower, 0) == 1.0f);
    CHECK(At(f, k, NeighbourSlot::kLeftFollower, 1) == Approx(-20.0 + 2.0 * tau).margin(kExact));
    CHECK(At(f, k, NeighbourSlot::kLeftFollower, 2) == Approx(3.4).margin(kExact));
  }
  CHECK(SlotEmpty(f, NeighbourSlot::kFollower));
  CHECK(SlotEmpty(f, NeighbourSlot::kLeftLeader));
  CHECK(SlotEmpty(f, NeighbourSlot::kRightLeader));
  CHECK(SlotEmpty(f, NeighbourSlot::kRightFollower));
  CHECK(SlotEmpty(f, NeighbourSlot::kLeftSecondLeader));  // the own lane's second car (3) has no slot
  CHECK(SlotEmpty(f, NeighbourSlot::kRightSecondLeader));
  // A longer range takes vehicle 5 as the right leader.
  NeighbourGridOptions wide;
  wide.ahead_m = 200.0;
  CHECK(At(SlotsOf(scene, 0, wide), 15, NeighbourSlot::kRightLeader, 1) == Approx(160.0).margin(kExact));

  SECTION("a neighbour observed for only part of the history is masked before it") {
    scene.agents[1] = Straight(2, 130.0, 0.2, 18.0, 6);  // 1 s of history: the last 6 grid steps
    const std::vector<float> g = SlotsOf(scene, 0);
    for (int k = 0; k < 16; ++k) CHECK(At(g, k, NeighbourSlot::kLeader, 0) == (k >= 10 ? 1.0f : 0.0f));
    CHECK(At(g, 9, NeighbourSlot::kLeader, 1) == 0.0f);
  }
}

TEST_CASE("Neighbour slots: the ego is a neighbour, the road edge has no lane beyond it", "[unit][prediction]") {
  PredictionScene scene;
  scene.highway = ThreeLanes();
  scene.agents.push_back(Straight(1, 100.0, -3.5, 20.0));  // the target in lane 1, the rightmost
  std::vector<float> f = SlotsOf(scene, 0);
  for (int s = 0; s < S; ++s) CHECK(SlotEmpty(f, static_cast<NeighbourSlot>(s)));
  // The ego in the lane to the left, 10 m ahead: the target's left leader.
  scene.ego = Straight(0, 110.0, 0.0, 21.0);
  f = SlotsOf(scene, 0);
  CHECK(At(f, 15, NeighbourSlot::kLeftLeader, 0) == 1.0f);
  CHECK(At(f, 15, NeighbourSlot::kLeftLeader, 1) == Approx(10.0).margin(kExact));
  CHECK(At(f, 15, NeighbourSlot::kLeftLeader, 3) == Approx(1.0).margin(kExact));
  // A vehicle right of the road edge (on the shoulder, y = -7 m) is in no slot: lane 1 has no
  // right lane, so the right slots stay empty.
  scene.agents.push_back(Straight(2, 105.0, -7.0, 20.0));
  f = SlotsOf(scene, 0);
  CHECK(SlotEmpty(f, NeighbourSlot::kRightLeader));
  CHECK(SlotEmpty(f, NeighbourSlot::kRightFollower));
  CHECK(SlotEmpty(f, NeighbourSlot::kLeader));
  // The same vehicle at the other side of the target in lane 3 would be two lanes away: none.
  scene.agents[1] = Straight(2, 105.0, 3.5, 20.0);
  f = SlotsOf(scene, 0);
  for (int s : {0, 1, 3, 4, 5, 6, 7}) CHECK(SlotEmpty(f, static_cast<NeighbourSlot>(s)));
}


TEST_CASE("Neighbour slots: a neighbour drifting toward the target's lane has its lateral speed and lane offset", "[unit][prediction]") {
  PredictionScene scene;
  scene.highway = ThreeLanes();
  // The target in lane 2 (centre y = 0) drifting right at 0.2 m/s, slightly left of its centre.
  AgentHistory target = Straight(1, 100.0, 0.3, 20.0);
  // The left leader, 15 m ahead, moving right toward lane 2 at 0.5 m/s (heading -atan(0.5/18)).
  AgentHistory left = Straight(2, 115.0, 3.4, 18.0);
  const double heading = std::atan2(-0.5, 18.0);
  for (std::size_t k = 0; k < 16; ++k) {
    const double tau = -0.2 * (15 - static_cast<double>(k));
    target.samples[k].state.y_m = 0.3 - 0.2 * tau;
    left.samples[k].state.y_m = 2.2 - 0.5 * tau;  // 2.2 m at the present: still in lane 3 (from 1.75 m)
    left.samples[k].state.heading_rad = heading;
    left.samples[k].state.speed_mps = std::hypot(18.0, 0.5);
  }
  scene.agents = {target, left};
  const std::vector<float> f = SlotsOf(scene, 0);
  for (int k = 0; k < 16; ++k) {
    const double tau = -0.2 * (15 - k);
    REQUIRE(At(f, k, NeighbourSlot::kLeftLeader, 0) == 1.0f);
    CHECK(At(f, k, NeighbourSlot::kLeftLeader, 2) == Approx(1.9 - 0.3 * tau).margin(kExact));  // relative y
    CHECK(At(f, k, NeighbourSlot::kLeftLeader, 4) == Approx(-0.5).margin(kExact));             // its own lateral speed
    // Its offset from the centre of the target's present lane (y = 0), not from the target.
    CHECK(At(f, k, NeighbourSlot::kLeftLeader, 5) == Approx(2.2 - 0.5 * tau).margin(kExact));
  }
  // A vehicle without heading (straight) has no lateral speed; its offset is its lane's 3.5 m.
  scene.agents[1] = Straight(2, 115.0, 3.5, 18.0);
  const std::vector<float> g = SlotsOf(scene, 0);
  CHECK(At(g, 15, NeighbourSlot::kLeftLeader, 4) == 0.0f);
  CHECK(At(g, 15, NeighbourSlot::kLeftLeader, 5) == Approx(3.5).margin(kExact));
}

TEST_CASE("Neighbour slots: the second-nearest car ahead in an adjacent lane, whatever the order of the candidates", "[unit][prediction]") {
  PredictionScene scene;
  scene.highway = ThreeLanes();
  scene.agents.push_back(Straight(1, 100.0, 0.0, 20.0));   // the target, lane 2
  scene.agents.push_back(Straight(2, 160.0, 3.5, 21.0));   // left lane, 60 m ahead: the second leader
  scene.agents.push_back(Straight(3, 190.0, 3.5, 22.0));   // left lane, 90 m ahead: third, in no slot
  scene.agents.push_back(Straight(4, 130.0, 3.5, 19.0));   // left lane, 30 m ahead: the leader
  scene.agents.push_back(Straight(5, 250.0, -3.5, 20.0));  // right lane, 150 m ahead: beyond 100 m
  scene.agents.push_back(Straight(6, 140.0, -3.5, 20.0));  // right lane, 40 m ahead: the right leader
  const auto check = [](const std::vector<float>& f) {
    CHECK(At(f, 15, NeighbourSlot::kLeftLeader, 1) == Approx(30.0).margin(kExact));
    CHECK(At(f, 15, NeighbourSlot::kLeftSecondLeader, 0) == 1.0f);
    CHECK(At(f, 15, NeighbourSlot::kLeftSecondLeader, 1) == Approx(60.0).margin(kExact));
    CHECK(At(f, 15, NeighbourSlot::kLeftSecondLeader, 3) == Approx(1.0).margin(kExact));
    CHECK(At(f, 15, NeighbourSlot::kRightLeader, 1) == Approx(40.0).margin(kExact));
    CHECK(SlotEmpty(f, NeighbourSlot::kRightSecondLeader));  // the only other right car is out of range
    CHECK(SlotEmpty(f, NeighbourSlot::kLeader));
  };
  check(SlotsOf(scene, 0));
  std::swap(scene.agents[1], scene.agents[3]);  // the nearer car first
  check(SlotsOf(scene, 0));
  std::swap(scene.agents[2], scene.agents[3]);  // the farthest before the second
  check(SlotsOf(scene, 0));
}

TEST_CASE("Neighbour slots: a neighbour's own acceleration", "[unit][prediction]") {
  PredictionScene scene;
  scene.highway = ThreeLanes();
  scene.agents.push_back(Straight(1, 100.0, 0.0, 20.0));  // the target, lane 2
  AgentHistory right = Straight(2, 120.0, -3.5, 18.0);    // the right leader, braking at 1.5 m/s^2
  for (std::size_t k = 0; k < right.samples.size(); ++k) right.samples[k].state.accel_mps2 = -1.5;
  scene.agents.push_back(right);
  const std::vector<float> f = SlotsOf(scene, 0);
  for (int k = 0; k < 16; ++k) CHECK(At(f, k, NeighbourSlot::kRightLeader, 6) == Approx(-1.5).margin(kExact));
  CHECK(At(f, 15, NeighbourSlot::kLeader, 6) == 0.0f);  // an empty slot's acceleration is masked
}
