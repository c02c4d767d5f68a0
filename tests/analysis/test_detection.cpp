// Savitzky-Golay derivatives and the lane-change detection rule on hand-made tracks.
#include <catch2/catch.hpp>
#include <cmath>

#include "analysis/synthetic.hpp"
#include "safelane/analysis/lane_change_detection.hpp"
#include "safelane/core/error.hpp"

using namespace safelane;
using safelane::test::MakeTrack;
using safelane::test::Quintic;

namespace {
// A least-squares polynomial fit reproduces any polynomial of its degree exactly; what is left
// is rounding in the QR solve and in sums of ~20 terms of size ~1e3.
constexpr double kExactFitTolerance = 1e-7;
// Detection on the noise-free quintic: the smoothed v_y crosses the threshold within one sample
// of where the exact v_y does, plus the smoothing's spread near the profile's ends (where y''
// starts from 0 the cubic fit over 2.1 s lags by about a sample): two samples.
constexpr double kStartEndTolerance_s = 0.2;
// With 5 cm white position noise (NGSIM's is of this order) the smoothed v_y still has
// ~2 cm/s noise: start and end move by up to half a second.
constexpr double kNoisyStartEndTolerance_s = 0.5;
}  // namespace

TEST_CASE("Savitzky-Golay is exact on a cubic, including the shifted windows at the ends", "[unit][analysis]") {
  std::vector<double> y;
  const double dt = 0.1;
  auto f = [](double t) { return 2.0 - 1.5 * t + 0.7 * t * t - 0.05 * t * t * t; };
  for (int i = 0; i < 60; ++i) y.push_back(f(dt * i));
  const auto d0 = SavitzkyGolay(y, dt, 0), d1 = SavitzkyGolay(y, dt, 1), d2 = SavitzkyGolay(y, dt, 2),
             d3 = SavitzkyGolay(y, dt, 3);
  for (int i = 0; i < 60; ++i) {
    const double t = dt * i;
    CHECK(d0[i] == Approx(f(t)).margin(kExactFitTolerance));
    CHECK(d1[i] == Approx(-1.5 + 1.4 * t - 0.15 * t * t).margin(kExactFitTolerance));
    CHECK(d2[i] == Approx(1.4 - 0.3 * t).margin(kExactFitTolerance));
    CHECK(d3[i] == Approx(-0.3).margin(kExactFitTolerance));
  }
}

TEST_CASE("Savitzky-Golay rejects a window longer than the data and a derivative above the order", "[unit][analysis]") {
  const std::vector<double> y(10, 1.0);
  CHECK_THROWS_AS(SavitzkyGolay(y, 0.1, 1), InvalidParameter);  // 21-sample default window
  SavitzkyGolayOptions o;
  o.half_window = 2;
  o.order = 2;
  CHECK_THROWS_AS(SavitzkyGolay(y, 0.1, 3, o), InvalidParameter);
  CHECK_THROWS_AS(SavitzkyGolay(y, 0.0, 1, o), InvalidParameter);
}

TEST_CASE("a smooth lane change: start, end, direction and comfort figures", "[unit][analysis]") {
  const Quintic q{10.0, 5.0, 3.6};
  const LateralTrack tr = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); });
  LaneChangeDetectorOptions opt;
  const DetectionResult d = DetectLaneChanges(tr, opt);
  REQUIRE(d.changes.size() == 1);
  const HumanLaneChange& h = d.changes[0];
  CHECK(h.from_lane == 1);
  CHECK(h.to_lane == 2);
  CHECK(h.direction == +1);
  // The exact v_y crosses the threshold at t1 + tau and t1 + T - tau (symmetric profile).
  const double thr = opt.lateral_speed_threshold_mps;
  const double start = test::FirstCrossing([&](double t) { return q.Vy(t); }, thr, q.t1_s, q.t1_s + q.duration_s);
  const double end = 2.0 * q.t1_s + q.duration_s - start;
  CHECK(h.start_time_s == Approx(start).margin(kStartEndTolerance_s));
  CHECK(h.end_time_s == Approx(end).margin(kStartEndTolerance_s));
  CHECK(h.duration_s == Approx(end - start).margin(2 * kStartEndTolerance_s));
  CHECK(h.distance_m == Approx(15.0 * h.duration_s).epsilon(1e-9));
  // From the smoothed y: the fits that reach over the profile's ends are off by millimetres.
  constexpr double kSmoothedPositionError_m = 0.01;
  CHECK(h.lateral_displacement_m == Approx(q.Y(h.end_time_s) - q.Y(h.start_time_s)).margin(kSmoothedPositionError_m));
  CHECK_FALSE(h.start_bounded);
  CHECK_FALSE(h.end_bounded);
  CHECK(std::isnan(h.leader_gap_m));
}

TEST_CASE("the peak lateral acceleration of a quintic change is its closed form", "[unit][analysis]") {
  // A degree-5 fit is exact on the quintic wherever its window does not reach the profile's
  // ends. The acceleration peaks at s = 0.211, 1.06 s after the start: with half_window 8
  // (0.8 s) the fits around the peak see only the quintic.
  const Quintic q{10.0, 5.0, -3.6};
  const LateralTrack tr = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t) + 3.6; });
  LaneChangeDetectorOptions opt;
  opt.smoothing.order = 5;
  opt.smoothing.half_window = 8;
  const DetectionResult d = DetectLaneChanges(tr, opt);
  REQUIRE(d.changes.size() == 1);
  const HumanLaneChange& h = d.changes[0];
  CHECK(h.direction == -1);
  // The peak over the samples of the exact y_tt (the samples are 0.1 s apart).
  double sampled_peak = 0.0;
  for (std::size_t i = h.start_index; i <= h.end_index; ++i) sampled_peak = std::max(sampled_peak, std::abs(q.Ay(0.1 * i)));
  CHECK(h.peak_lat_acc_mps2 == Approx(sampled_peak).epsilon(1e-6));
  // ... which is the closed form to within the sampling (y_tt is flat at its peak: < 0.3 %).
  constexpr double kSamplingOfPeak = 3e-3;
  CHECK(h.peak_lat_acc_mps2 == Approx(q.PeakAccel()).epsilon(kSamplingOfPeak));
  // The default cubic fit over 2.1 s flattens the peak: 11 % low on this 5 s change (measured;
  // docs/lane-change-analysis.md gives the bias and the sensitivity on NGSIM). It errs low, i.e.
  // in the human's favour in the comparison.
  const DetectionResult d3 = DetectLaneChanges(tr);
  REQUIRE(d3.changes.size() == 1);
  constexpr double kCubicFitBiasT5 = 0.15;
  CHECK(d3.changes[0].peak_lat_acc_mps2 == Approx(q.PeakAccel()).epsilon(kCubicFitBiasT5));
  CHECK(d3.changes[0].peak_lat_acc_mps2 < q.PeakAccel());
}

TEST_CASE("a noisy lane change is found once, near its noise-free start and end", "[unit][analysis]") {
  const Quintic q{10.0, 5.0, 3.6};
  const LateralTrack clean = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); });
  const DetectionResult d0 = DetectLaneChanges(clean);
  REQUIRE(d0.changes.size() == 1);
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u}) {
    const LateralTrack noisy = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); }, 0.05, seed);
    const DetectionResult d = DetectLaneChanges(noisy);
    INFO("seed " << seed);
    REQUIRE(d.changes.size() == 1);
    CHECK(d.changes[0].start_time_s == Approx(d0.changes[0].start_time_s).margin(kNoisyStartEndTolerance_s));
    CHECK(d.changes[0].end_time_s == Approx(d0.changes[0].end_time_s).margin(kNoisyStartEndTolerance_s));
  }
}

TEST_CASE("no lane change: straight driving, and jitter on a lane line", "[unit][analysis]") {
  const LateralTrack straight = MakeTrack(30.0, 15.0, [](double) { return 0.3; }, 0.05, 11);
  const DetectionResult a = DetectLaneChanges(straight);
  CHECK(a.changes.empty());
  CHECK(a.crossings == 0);
  // Weaving +-0.3 m around the boundary every 1.2 s: in each lane for less than min_dwell_s.
  const LateralTrack jitter = MakeTrack(30.0, 15.0, [](double t) { return 1.8 + 0.3 * std::sin(2.0 * M_PI * t / 1.2); });
  const DetectionResult b = DetectLaneChanges(jitter);
  CHECK(b.changes.empty());
}

TEST_CASE("two lane changes: out and back", "[unit][analysis]") {
  const Quintic out{8.0, 5.0, 3.6}, back{22.0, 5.0, -3.6};
  const LateralTrack tr = MakeTrack(40.0, 15.0, [&](double t) { return out.Y(t) + back.Y(t); });
  const DetectionResult d = DetectLaneChanges(tr);
  REQUIRE(d.changes.size() == 2);
  CHECK(d.changes[0].direction == +1);
  CHECK(d.changes[1].direction == -1);
  CHECK(d.changes[0].end_time_s < d.changes[1].start_time_s);
  CHECK(d.changes[0].start_time_s == Approx(8.4).margin(0.3));
  CHECK(d.changes[1].end_time_s == Approx(26.6).margin(0.3));
}

TEST_CASE("a change at the very start of a track is dropped, and counted", "[unit][analysis]") {
  const Quintic q{0.2, 5.0, 3.6};
  const LateralTrack tr = MakeTrack(20.0, 15.0, [&](double t) { return q.Y(t); });
  const DetectionResult d = DetectLaneChanges(tr);
  CHECK(d.crossings == 1);
  CHECK(d.changes.empty());
  CHECK(d.dropped_at_track_end == 1);
}

TEST_CASE("the leader's speed is estimated from the gap's rate", "[unit][analysis]") {
  const Quintic q{10.0, 5.0, 3.6};
  LateralTrack tr = MakeTrack(30.0, 15.0, [&](double t) { return q.Y(t); });
  // Leader 25 m ahead, 2 m/s slower: the gap shrinks at 2 m/s.
  for (std::size_t i = 0; i < tr.size(); ++i) tr.gap_m[i] = 40.0 - 2.0 * 0.1 * static_cast<double>(i);
  const DetectionResult d = DetectLaneChanges(tr);
  REQUIRE(d.changes.size() == 1);
  const HumanLaneChange& h = d.changes[0];
  CHECK(h.leader_gap_m == Approx(40.0 - 2.0 * h.start_time_s).margin(1e-9));
  // v_x from the smoothed x is exact (x linear); v_y is small but adds nothing to v_x.
  CHECK(h.leader_speed_mps == Approx(13.0).margin(1e-6));
}

TEST_CASE("the detector's options and tracks are validated, naming the field", "[unit][analysis]") {
  LaneChangeDetectorOptions o;
  o.lateral_speed_threshold_mps = -1.0;
  try {
    o.Validate();
    FAIL("no throw");
  } catch (const InvalidParameter& e) {
    CHECK(std::string(e.what()).find("lateral_speed_threshold_mps") != std::string::npos);
  }
  LateralTrack tr = MakeTrack(5.0, 15.0, [](double) { return 0.0; });
  tr.lane.pop_back();
  CHECK_THROWS_AS(DetectLaneChanges(tr), InvalidParameter);
}
