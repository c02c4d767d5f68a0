// The protocol on hand-made tracks: downsampling by frame number, windows, heading, leader
// speed from the gap, lane-change labels and crossing times, the id split, the features,
// history resampling and the normalisation round trip.
#include <catch2/catch.hpp>
#include <cmath>
#include <set>
#include <stdexcept>
#include <string>

#include "safelane/prediction/dataset.hpp"
#include "safelane/prediction/neighbour_grid.hpp"
#include "safelane/prediction/training.hpp"

using namespace safelane;

namespace {
constexpr double kTight = 1e-9;  // exact arithmetic up to double rounding

// A straight track at `speed` from frame `first` to `last`, in NGSIM lane `lane`.
NgsimTrack StraightTrack(int id, long first, long last, double speed, int lane = 3) {
  NgsimTrack t;
  t.vehicle_id = id;
  for (long f = first; f <= last; ++f) {
    NgsimRecord r;
    r.vehicle_id = id;
    r.frame = f;
    r.x_m = speed * 0.1 * static_cast<double>(f);
    r.y_m = -8.0;
    r.speed_mps = speed;
    r.lane = lane;
    r.gap_m = 30.0 + 0.1 * static_cast<double>(f - first);  // leader 1 m/s faster
    t.records.push_back(r);
  }
  return t;
}
}  // namespace

TEST_CASE("Downsampling keeps even frame numbers, not every second row", "[unit][prediction]") {
  ProtocolOptions o;
  const NgsimTrack t = StraightTrack(1, 101, 200, 10.0);  // starts on an odd frame
  const ProcessedTrack p = ProcessTrack(t, o);
  REQUIRE(p.samples.size() == 50);  // frames 102, 104, ..., 200
  CHECK(p.frames.front() == 102);
  CHECK(p.frames.back() == 200);
  CHECK(p.samples.front().state.t_s == Approx(10.2));
  CHECK(p.samples[1].state.t_s - p.samples[0].state.t_s == Approx(0.2));
  CHECK(p.samples[10].state.heading_rad == Approx(0.0).margin(kTight));
  // leader speed = own speed + d(gap)/dt = 10 + 1
  CHECK(p.samples[10].leader_speed_mps == Approx(11.0));

  std::vector<Window> w;
  AppendWindows(p, 0, o, w);
  REQUIRE(w.size() == 50 - 15);  // every sample with 15 before it
  CHECK(w.front().present == 15);
  long with_future = 0;
  for (const auto& x : w) with_future += x.has_future;
  CHECK(with_future == 50 - 15 - 25);
}

TEST_CASE("Features of a hand-made history", "[unit][prediction]") {
  ProtocolOptions o;
  const ProcessedTrack p = ProcessTrack(StraightTrack(1, 0, 60, 10.0), o);
  const Highway hw(o.highway);
  std::vector<float> f(16 * kFeatureCount);
  HistoryFeatures(&p.samples[0], 16, hw, f.data());
  const float* present = &f[15 * kFeatureCount];
  const float* oldest = &f[0];
  CHECK(present[0] == Approx(0.0));
  CHECK(oldest[0] == Approx(-30.0));  // 3 s at 10 m/s behind the present
  CHECK(oldest[1] == Approx(0.0));
  CHECK(present[2] == Approx(10.0));
  CHECK(present[4] == Approx(-8.0 - hw.LaneCenterY(hw.NearestLane(-8.0))).margin(1e-5));
  CHECK(present[5] == 1.0f);
  CHECK(present[6] == Approx(30.0 + 3.0));
  CHECK(present[7] == Approx(3.3));
  CHECK(present[8] == Approx(1.0));
}

TEST_CASE("Lane changes: direction, crossing time, minimum dwell", "[unit][prediction]") {
  ProtocolOptions o;
  NgsimTrack t = StraightTrack(5, 0, 199, 10.0, 3);
  for (auto& r : t.records)
    if (r.frame >= 80) r.lane = 2;  // to the left at frame 80 (8.0 s)
  for (auto& r : t.records)
    if (r.frame >= 150) r.lane = 3;  // back to the right at 15.0 s
  for (auto& r : t.records)
    if (r.frame >= 120 && r.frame < 125) r.lane = 1;  // 0.5 s flicker: not a change
  const auto ch = DetectLaneChanges(t, o);
  REQUIRE(ch.size() == 2);
  CHECK(ch[0].direction == Manoeuvre::kLeft);
  CHECK(ch[0].frame == 80);
  CHECK(ch[0].time_s == Approx(8.0));
  CHECK(ch[0].from_lane == 3);
  CHECK(ch[0].to_lane == 2);
  CHECK(ch[1].direction == Manoeuvre::kRight);
  CHECK(ch[1].time_s == Approx(15.0));

  const ProcessedTrack p = ProcessTrack(t, o);
  std::vector<Window> w;
  AppendWindows(p, 0, o, w);
  auto at = [&](double time) {
    for (const auto& x : w)
      if (std::abs(p.samples[x.present].state.t_s - time) < 1e-6) return x;
    FAIL("no window at " << time);
    return Window{};
  };
  CHECK(at(3.8).label == Manoeuvre::kKeep);  // the crossing is 4.2 s ahead: beyond the 4 s horizon
  CHECK(at(4.0).label == Manoeuvre::kLeft);  // (t, t + 4 s] includes the crossing at 8.0 s
  CHECK(at(4.2).time_to_change_s == Approx(3.8));
  CHECK(at(7.8).label == Manoeuvre::kLeft);
  CHECK(at(8.0).label == Manoeuvre::kKeep);  // the crossing is not after the present any more
  CHECK(at(8.0).time_since_change_s == Approx(0.0).margin(1e-9));
  CHECK(at(12.0).label == Manoeuvre::kRight);
  CHECK(at(17.0).label_known == false);  // the track ends 2.9 s later: no label
  CHECK(at(15.8).label_known == true);
}

TEST_CASE("Split by vehicle id is 70/10/20 and deterministic", "[unit][prediction]") {
  ProtocolOptions o;
  std::vector<int> ids;
  for (int i = 0; i < 100; ++i) ids.push_back(1000 + 7 * i);
  const auto s1 = SplitByVehicleId(ids, o);
  int counts[3] = {0, 0, 0};
  for (Split s : s1) counts[static_cast<int>(s)]++;
  CHECK(counts[0] == 70);
  CHECK(counts[1] == 10);
  CHECK(counts[2] == 20);
  std::vector<int> reversed(ids.rbegin(), ids.rend());
  const auto s2 = SplitByVehicleId(reversed, o);
  for (std::size_t i = 0; i < ids.size(); ++i) CHECK(s2[ids.size() - 1 - i] == s1[i]);  // order-independent
  ProtocolOptions other = o;
  other.split_seed = 7;
  CHECK(SplitByVehicleId(ids, other) != s1);
  // two tracks of one vehicle share a split
  const auto dup = SplitByVehicleId({5, 9, 5}, o);
  CHECK(dup[0] == dup[2]);
}

TEST_CASE("History resampling: identity on the 5 Hz grid, interpolation at 10 Hz", "[unit][prediction]") {
  AgentHistory a10, a5;
  for (int k = 0; k <= 30; ++k) {
    HistorySample s;
    s.state.t_s = 0.1 * k;
    s.state.x_m = 2.0 * s.state.t_s * s.state.t_s;  // accelerating
    s.state.speed_mps = 4.0 * s.state.t_s;
    a10.samples.push_back(s);
    if (k % 2 == 0) a5.samples.push_back(s);
  }
  const auto r5 = ResampleHistory(a5, 16, 0.2);
  const auto r10 = ResampleHistory(a10, 16, 0.2);
  REQUIRE(r5.size() == 16);
  for (int k = 0; k < 16; ++k) {
    CHECK(r5[k].state.x_m == a5.samples[k].state.x_m);
    CHECK(r10[k].state.x_m == Approx(r5[k].state.x_m).margin(kTight));
  }
  // short history: extended backwards at the oldest sample's velocity
  AgentHistory one;
  HistorySample s;
  s.state.t_s = 5.0;
  s.state.x_m = 100.0;
  s.state.speed_mps = 10.0;
  one.samples.push_back(s);
  const auto r = ResampleHistory(one, 16, 0.2);
  CHECK(r.front().state.x_m == Approx(70.0));
  CHECK(r.front().state.t_s == Approx(2.0));
}

TEST_CASE("Normalisation round trip", "[unit][prediction]") {
  ProtocolOptions o;
  std::vector<NgsimTrack> tracks;
  for (int i = 0; i < 10; ++i) tracks.push_back(StraightTrack(100 + i, 0, 120, 8.0 + i));
  const Dataset d = BuildDataset(tracks, o, "synthetic");
  const auto w = d.Select(-1, true, false);
  REQUIRE(!w.empty());
  const WindowTensors t = MakeWindowTensors(d, w, 16, 25);
  const Normalisation n = ComputeNormalisation(t, kFeatureCount);
  std::vector<int> all(w.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  const Batch<float> b = MakeBatch(t, all, n, kFeatureCount);
  constexpr double kFloatRoundTrip = 1e-4;  // float storage of metre-scale values
  for (int k = 0; k < 16; ++k)
    for (int f = 0; f < kFeatureCount; ++f)
      for (Eigen::Index j = 0; j < b.size(); j += 7)
        CHECK(b.history[k](f, j) * n.input_std[f] + n.input_mean[f] == Approx(t.history(k * kFeatureCount + f, j)).margin(kFloatRoundTrip));
  // speed is standardised: mean 0, std 1 over the data
  double mean = 0, sq = 0, cnt = 0;
  for (int k = 0; k < 16; ++k)
    for (Eigen::Index j = 0; j < b.size(); ++j) {
      mean += b.history[k](2, j);
      sq += b.history[k](2, j) * b.history[k](2, j);
      ++cnt;
    }
  CHECK(mean / cnt == Approx(0.0).margin(1e-4));
  CHECK(sq / cnt == Approx(1.0).epsilon(1e-3));
  // constant velocity on a straight track: the residual target is zero
  CHECK(t.residual.cwiseAbs().maxCoeff() < 1e-3);
}

TEST_CASE("Mirror augmentation negates the lateral features and swaps left and right", "[unit][prediction]") {
  WindowTensors t;
  const int H = 3, N = 2, n = 3;
  t.history.resize(H * kFeatureCount, n);
  for (Eigen::Index i = 0; i < t.history.size(); ++i) t.history.data()[i] = 0.25f * static_cast<float>(i + 1);
  t.residual.resize(2 * N, n);
  for (Eigen::Index i = 0; i < t.residual.size(); ++i) t.residual.data()[i] = 0.5f * static_cast<float>(i + 1);
  t.labels = {static_cast<int>(Manoeuvre::kKeep), static_cast<int>(Manoeuvre::kLeft), static_cast<int>(Manoeuvre::kRight)};
  const WindowTensors original = t;
  AppendMirrorImages(t, kFeatureCount);
  REQUIRE(t.history.cols() == 2 * n);
  REQUIRE(t.residual.cols() == 2 * n);
  REQUIRE(t.labels.size() == 2u * n);
  CHECK(t.history.leftCols(n) == original.history);  // the originals are kept as they were
  CHECK(t.residual.leftCols(n) == original.residual);
  const std::set<std::string> lateral = {"dy_m", "lane_offset_m"};
  for (int k = 0; k < H; ++k)
    for (int f = 0; f < kFeatureCount; ++f) {
      const float sign = lateral.count(FeatureNames()[f]) ? -1.0f : 1.0f;
      for (int j = 0; j < n; ++j) CHECK(t.history(k * kFeatureCount + f, n + j) == sign * original.history(k * kFeatureCount + f, j));
    }
  for (int r = 0; r < 2 * N; ++r)
    for (int j = 0; j < n; ++j) CHECK(t.residual(r, n + j) == (r % 2 ? -1.0f : 1.0f) * original.residual(r, j));  // (x, y) pairs
  CHECK(t.labels[n + 0] == static_cast<int>(Manoeuvre::kKeep));
  CHECK(t.labels[n + 1] == static_cast<int>(Manoeuvre::kRight));
  CHECK(t.labels[n + 2] == static_cast<int>(Manoeuvre::kLeft));
  CHECK_THROWS_AS(AppendMirrorImages(t, kFeatureCount - 1), std::invalid_argument);
}

TEST_CASE("Mirror augmentation swaps the left and right neighbour slots and negates their lateral features", "[unit][prediction]") {
  constexpr int S = kNeighbourSlots, G = kNeighbourFeatureCount;
  WindowTensors t;
  const int H = 2, n = 2;
  t.history.setZero(H * kFeatureCount, n);
  t.residual.setZero(2, n);
  t.labels = {static_cast<int>(Manoeuvre::kKeep), static_cast<int>(Manoeuvre::kKeep)};
  t.neighbours.resize(H * S * G, n);
  for (Eigen::Index i = 0; i < t.neighbours.size(); ++i) t.neighbours.data()[i] = 0.5f * static_cast<float>(i + 1);
  const WindowTensors original = t;
  AppendMirrorImages(t, kFeatureCount);
  REQUIRE(t.neighbours.cols() == 2 * n);
  CHECK(t.neighbours.leftCols(n) == original.neighbours);
  using Slot = NeighbourSlot;
  const std::vector<std::pair<Slot, Slot>> image = {
      {Slot::kLeader, Slot::kLeader},           {Slot::kFollower, Slot::kFollower},
      {Slot::kLeftLeader, Slot::kRightLeader},  {Slot::kLeftFollower, Slot::kRightFollower},
      {Slot::kRightLeader, Slot::kLeftLeader},  {Slot::kRightFollower, Slot::kLeftFollower},
      {Slot::kLeftSecondLeader, Slot::kRightSecondLeader}, {Slot::kRightSecondLeader, Slot::kLeftSecondLeader}};
  REQUIRE(image.size() == static_cast<std::size_t>(S));
  const std::set<std::string> lateral = {"rel_y_m", "lateral_speed_mps", "lane_offset_m"};
  for (int k = 0; k < H; ++k)
    for (const auto& [from, to] : image)
      for (int g = 0; g < G; ++g) {
        const float sign = lateral.count(NeighbourFeatureNames()[g]) ? -1.0f : 1.0f;
        const int r_from = (k * S + static_cast<int>(from)) * G + g, r_to = (k * S + static_cast<int>(to)) * G + g;
        for (int j = 0; j < n; ++j) CHECK(t.neighbours(r_to, n + j) == sign * original.neighbours(r_from, j));
      }
}
