// The training data of the learned lane-change planner (analysis/lane_change_training_data.hpp)
// on hand-made tracks: a clean minimum-jerk change at constant speed behind a leader that pulls
// away at a constant rate, a track without a change, a change too early in its track for a
// window, the target lane's vehicles from other tracks of the same frames, and the split by
// vehicle id.
#include <catch2/catch.hpp>
#include <algorithm>
#include <set>

#include "safelane/analysis/lane_change_training_data.hpp"
#include "synthetic.hpp"

using namespace safelane;
using safelane::test::MakeTrack;
using safelane::test::Quintic;
using safelane::test::ToReaderTrack;

namespace {

constexpr double kSpeed = 20.0, kGap0 = 30.0, kGapRate = 1.0;  // leader 1 m/s faster

LateralTrack CleanChange(double t1_s = 10.0) {
  const Quintic q{t1_s, 5.0, 3.5};
  LateralTrack tr = MakeTrack(30.0, kSpeed, [q](double t) { return q.Y(t); });
  for (std::size_t i = 0; i < tr.size(); ++i) tr.gap_m[i] = kGap0 + kGapRate * tr.dt_s * static_cast<double>(i);
  return tr;
}

// A vehicle keeping lateral position y at `speed_mps`, `dx0_m` ahead of the ego's front at t = 0.
LateralTrack Keeping(double y_m, double speed_mps, double dx0_m) {
  LateralTrack tr = MakeTrack(30.0, speed_mps, [y_m](double) { return y_m; });
  for (double& x : tr.x_m) x += dx0_m;
  return tr;
}

}  // namespace

TEST_CASE("training data: the target lane's leader and follower come from the same recording's frames", "[lc_data]") {
  constexpr long long kScene = 1'000'000'000;
  std::vector<NgsimTrack> tracks = {
      ToReaderTrack(CleanChange(), 1, kScene),
      ToReaderTrack(Keeping(3.5, kSpeed + 2.0, 25.0), 2, kScene),    // target-lane leader, 2 m/s faster
      ToReaderTrack(Keeping(3.5, kSpeed - 1.0, -15.0), 3, kScene),   // target-lane follower, 1 m/s slower
      ToReaderTrack(Keeping(3.5, kSpeed, 60.0), 4, kScene),          // ahead of the leader: not the nearest
      ToReaderTrack(Keeping(0.0, kSpeed, 10.0), 5, kScene),          // in the source lane: not the target's
      ToReaderTrack(Keeping(3.5, kSpeed, 5.0), 6, kScene + 3'600'000),  // another recording: not there
  };
  const LaneChangeTrainingData d = BuildLaneChangeTrainingData(tracks);
  const auto ego = std::find_if(d.examples.begin(), d.examples.end(), [](const LaneChangeExample& e) { return e.vehicle_id == 1; });
  REQUIRE(ego != d.examples.end());
  const LaneChangeExample& e = *ego;
  const std::size_t i0 = DetectLaneChanges(ToLateralTrack(tracks[0]), {}).changes.at(0).start_index;
  const int last = e.window_steps() - 1;
  for (int s = 0; s <= last; ++s) {
    const double t = 0.1 * static_cast<double>(i0 - static_cast<std::size_t>((last - s) * 2));
    CHECK(e.Feature(s, kLcTargetLeaderPresent) == 1.0);
    CHECK(e.Feature(s, kLcTargetLeaderGap) == Approx(25.0 + 2.0 * t).margin(1e-9));
    CHECK(e.Feature(s, kLcTargetLeaderRelativeSpeed) == Approx(2.0).margin(1e-12));
    CHECK(e.Feature(s, kLcTargetFollowerPresent) == 1.0);
    CHECK(e.Feature(s, kLcTargetFollowerGap) == Approx(15.0 + 1.0 * t).margin(1e-9));
    CHECK(e.Feature(s, kLcTargetFollowerRelativeSpeed) == Approx(-1.0).margin(1e-12));
    CHECK(e.Feature(s, kLcLeaderPresent) == 1.0);  // the gap column, as before
  }
  // The safety penalty's vehicles at the start: the source leader and the target lane's two.
  REQUIRE(e.neighbours.size() == 3);
  CHECK(e.neighbours[0].lane == LaneChangeNeighbour::Lane::kSource);
  const double t0 = 0.1 * static_cast<double>(i0);
  CHECK(e.neighbours[1].lane == LaneChangeNeighbour::Lane::kTarget);
  CHECK(e.neighbours[1].ahead);
  CHECK(e.neighbours[1].gap_m == Approx(25.0 + 2.0 * t0).margin(1e-9));
  CHECK(e.neighbours[1].speed_mps == Approx(kSpeed + 2.0).margin(1e-12));
  CHECK(e.neighbours[1].length_m == LaneChangeTrainingDataOptions{}.leader_length_m);  // the data has no length
  CHECK(e.neighbours[2].lane == LaneChangeNeighbour::Lane::kTarget);
  CHECK_FALSE(e.neighbours[2].ahead);
  CHECK(e.neighbours[2].gap_m == Approx(-(15.0 + 1.0 * t0)).margin(1e-9));
  CHECK(e.neighbours[2].speed_mps == Approx(kSpeed - 1.0).margin(1e-12));
}

TEST_CASE("training data: a clean lane change gives its window and profile", "[lc_data]") {
  const LateralTrack tr = CleanChange();
  const LaneChangeTrainingDataOptions o;
  const LaneChangeTrainingData d = LaneChangeExamplesOfTrack(tr, 2, o);
  REQUIRE(d.changes == 1);
  REQUIRE(d.examples.size() == 1);
  const LaneChangeExample& e = d.examples[0];
  const HumanLaneChange h = DetectLaneChanges(tr, o.detector).changes.at(0);
  CHECK(e.split == 2);
  CHECK(e.direction == 1);
  CHECK(e.window_steps() == o.window_steps);
  CHECK(e.points() == o.profile_points);
  CHECK(e.duration_s == Approx(h.duration_s).margin(1e-12));
  CHECK(e.start_time_s == Approx(h.start_time_s).margin(1e-12));
  // The start is where |v_y| falls to the threshold: the quintic has moved only a few cm there.
  CHECK(e.lane_width_m == Approx(3.5).margin(0.1));
  CHECK(e.lane_width_m == Approx(std::abs(h.lateral_displacement_m)).margin(1e-9));
  // Tolerances 1e-9: Savitzky-Golay fits of degree 3 reproduce linear x(t), v(t), gap(t) up to rounding.
  CHECK(e.start_speed_mps == Approx(kSpeed).margin(1e-9));
  const int last = e.window_steps() - 1;
  const std::size_t i0 = h.start_index;
  for (int s = 0; s <= last; ++s) {
    const std::size_t i = i0 - static_cast<std::size_t>((last - s) * 2);  // 0.2 s = 2 samples
    CHECK(e.Feature(s, kLcSpeed) == Approx(kSpeed).margin(1e-12));
    CHECK(e.Feature(s, kLcAccel) == Approx(0.0).margin(1e-9));
    CHECK(e.Feature(s, kLcLeaderPresent) == 1.0);
    CHECK(e.Feature(s, kLcLeaderGap) == Approx(kGap0 + kGapRate * 0.1 * static_cast<double>(i)).margin(1e-9));
    CHECK(e.Feature(s, kLcLeaderRelativeSpeed) == Approx(kGapRate).margin(1e-9));
    CHECK(e.Feature(s, kLcLaneWidth) == e.lane_width_m);
    CHECK(e.Feature(s, kLcTargetLeaderPresent) == 0.0);  // no other track given
    CHECK(e.Feature(s, kLcTargetFollowerGap) == kLcMaxGap_m);
    // Before the start the vehicle is (nearly) still in the source lane: offset ~ -W, slow laterally.
    CHECK(e.Feature(s, kLcTargetOffset) == Approx(-e.lane_width_m).margin(0.05));
    CHECK(std::abs(e.Feature(s, kLcLateralSpeed)) <= o.detector.lateral_speed_threshold_mps + 1e-12);
  }
  CHECK(e.Feature(last, kLcTargetOffset) == Approx(-e.lane_width_m).margin(1e-12));  // the frame's definition
  // The profile: 0 -> 1 by definition, and the quintic's progress between the detected ends.
  // Tolerance 0.01: the detector's cubic Savitzky-Golay fit over 2.1 s of a quintic of 5 s.
  const Quintic q{10.0, 5.0, 3.5};
  const double ts = h.start_time_s, y0 = q.Y(ts), y1 = q.Y(h.end_time_s);
  CHECK(e.lateral_fraction.back() == Approx(1.0).margin(1e-12));
  for (int k = 0; k < e.points(); ++k) {
    const double t = ts + e.duration_s * (k + 1) / e.points();
    CHECK(e.lateral_fraction[k] == Approx((q.Y(t) - y0) / (y1 - y0)).margin(0.01));
    if (k > 0) CHECK(e.lateral_fraction[k] >= e.lateral_fraction[k - 1]);
    CHECK(e.longitudinal_residual_m[k] == Approx(0.0).margin(1e-9));  // constant speed
  }
  REQUIRE(e.neighbours.size() == 1);
  CHECK(e.neighbours[0].lane == LaneChangeNeighbour::Lane::kSource);
  CHECK(e.neighbours[0].ahead);
  CHECK(e.neighbours[0].gap_m == Approx(h.leader_gap_m).margin(1e-12));
  CHECK(e.neighbours[0].speed_mps == Approx(kSpeed + kGapRate).margin(1e-6));
}

TEST_CASE("training data: a change to the right is signed towards the target lane", "[lc_data]") {
  const Quintic q{10.0, 5.0, -3.5};
  const LateralTrack tr = MakeTrack(30.0, kSpeed, [q](double t) { return 3.5 + q.Y(t); });
  const LaneChangeTrainingData d = LaneChangeExamplesOfTrack(tr, 0);
  REQUIRE(d.examples.size() == 1);
  const LaneChangeExample& e = d.examples[0];
  CHECK(e.direction == -1);
  CHECK(e.Feature(e.window_steps() - 1, kLcTargetOffset) == Approx(-e.lane_width_m).margin(1e-12));
  CHECK(e.lateral_fraction[e.points() / 2 - 1] == Approx(0.5).margin(0.02));  // u = 1/2 of a symmetric quintic
  CHECK(e.Feature(0, kLcLeaderPresent) == 0.0);
  CHECK(e.Feature(0, kLcLeaderGap) == kLcMaxGap_m);
  CHECK(e.neighbours.empty());
}

TEST_CASE("training data: a track without a change gives no example", "[lc_data]") {
  const LateralTrack tr = MakeTrack(30.0, kSpeed, [](double t) { return 0.3 * std::sin(0.2 * t); });
  const LaneChangeTrainingData d = LaneChangeExamplesOfTrack(tr, 0);
  CHECK(d.changes == 0);
  CHECK(d.examples.empty());
}

TEST_CASE("training data: a change too early for its window is counted and dropped", "[lc_data]") {
  const LaneChangeTrainingData d = LaneChangeExamplesOfTrack(CleanChange(1.2), 0);
  CHECK(d.changes == 1);
  CHECK(d.dropped_short_history == 1);
  CHECK(d.examples.empty());
}

TEST_CASE("training data: the split is the protocol's by vehicle id and disjoint", "[lc_data]") {
  std::vector<NgsimTrack> tracks;
  std::vector<int> ids;
  for (int v = 1; v <= 20; ++v) {
    const LateralTrack lt = CleanChange(8.0 + 0.3 * v);
    NgsimTrack t = ToReaderTrack(lt, 100 + 7 * v, 3'600'000LL * v);
    ids.push_back(t.vehicle_id);
    tracks.push_back(std::move(t));
  }
  const LaneChangeTrainingData d = BuildLaneChangeTrainingData(tracks);
  REQUIRE(d.examples.size() == tracks.size());
  const std::vector<Split> expected = SplitByVehicleId(ids, ProtocolOptions{});
  std::set<int> of[3];
  for (std::size_t i = 0; i < d.examples.size(); ++i) {
    CHECK(d.examples[i].vehicle_id == ids[i]);
    CHECK(d.examples[i].split == static_cast<int>(expected[i]));
    of[d.examples[i].split].insert(d.examples[i].vehicle_id);
  }
  CHECK(of[0].size() == 14);  // 70 / 10 / 20 of 20 ids
  CHECK(of[1].size() == 2);
  CHECK(of[2].size() == 4);
  for (int a = 0; a < 3; ++a)
    for (int b = a + 1; b < 3; ++b)
      for (int id : of[a]) CHECK(of[b].count(id) == 0);
  CHECK(d.Select(2).size() == 4);
  CHECK(d.Select(-1).size() == 20);
}
