// The learned and cubic planners against the drivers (analysis/learned_planner_comparison.hpp)
// on hand-made tracks. The LSTM is made to plan the driver's own change: with zero weights
// its standardised outputs are 0, so its plan is the normalisation's output mean, set here to
// the driver's detected profile and duration. Its RMSE against the driver is then only the
// interpolation's, and its comfort figures are the driver's measured the same way.
#include <catch2/catch.hpp>

#include "safelane/analysis/learned_planner_comparison.hpp"
#include "synthetic.hpp"

using namespace safelane;
using safelane::test::MakeTrack;
using safelane::test::Quintic;
using safelane::test::ToReaderTrack;


TEST_CASE("learned planner comparison: an LSTM that plans the driver's change matches the driver", "[lc_compare]") {
  const Quintic q{10.0, 5.0, 3.5};
  const LateralTrack lt = MakeTrack(30.0, 20.0, [q](double t) { return q.Y(t); });
  std::vector<NgsimTrack> tracks;
  // Three recordings, not three cars side by side (each would be the others' target-lane neighbour).
  for (int v = 1; v <= 3; ++v) tracks.push_back(ToReaderTrack(lt, v, 3'600'000LL * v));
  LearnedPlannerComparisonOptions o;
  o.split = -1;
  const LaneChangeTrainingData data = LaneChangeExamplesOfTrack(ToLateralTrack(tracks[0]), 0, o.data);
  REQUIRE(data.examples.size() == 1);
  const LaneChangeExample& e = data.examples[0];

  LstmLaneChangePlannerModel m;
  m.architecture.hidden = 2;
  m.network = LstmLaneChangeNetwork<float>(m.architecture);  // all weights zero
  const int K = m.architecture.profile_points;
  m.normalisation.input_mean.assign(kLaneChangeFeatureCount, 0.0);
  m.normalisation.input_std.assign(kLaneChangeFeatureCount, 1.0);
  m.normalisation.input_used.assign(kLaneChangeFeatureCount, true);
  m.normalisation.output_mean = e.lateral_fraction;
  m.normalisation.output_mean.insert(m.normalisation.output_mean.end(), e.longitudinal_residual_m.begin(), e.longitudinal_residual_m.end());
  m.normalisation.output_mean.push_back(e.duration_s);
  m.normalisation.output_std.assign(static_cast<std::size_t>(2 * K + 1), 1.0);

  const LearnedPlannerComparison r = CompareLearnedPlanner(tracks, m, o);
  REQUIRE(r.records.size() == 3);
  CHECK(r.changes == 3);
  for (const LearnedPlannerRecord& x : r.records) {
    CHECK(x.lstm.duration_s == Approx(x.driver.duration_s).margin(1e-6));
    // Tolerance 0.02 m: a monotone cubic through 20 points of a smooth 3.5 m profile.
    CHECK(x.lstm.rmse_m < 0.02);
    // Tolerance 5 %: the driver's figures are filtered on the recorded track (which goes on
    // beyond the detected ends), the plan's on the plan held outside them.
    CHECK(x.lstm.peak_lat_acc_mps2 == Approx(x.driver.peak_lat_acc_mps2).epsilon(0.05));
    CHECK(x.lstm.rms_lat_acc_mps2 == Approx(x.driver.rms_lat_acc_mps2).epsilon(0.05));
    CHECK(x.driver.peak_lat_acc_mps2 < q.PeakAccel());  // the 2.1 s filter flattens the peak
    // The cubic plans the change too, from the same start to the same end.
    CHECK(x.cubic.planned);
    CHECK(x.cubic_y_m.back() == Approx(x.lane_width_m).margin(1e-3));  // its end is the detector's, to the planner's tolerance
    CHECK(x.cubic.rmse_m > x.lstm.rmse_m);
    CHECK(x.driver_y_m.front() == Approx(0.0).margin(1e-12));
    CHECK(x.driver_y_m.back() == Approx(x.lane_width_m).margin(1e-9));
    CHECK(x.lstm.safety_penalty_m2 == 0.0);  // no neighbours
  }
  // Identical changes: the mean is each one's value, and so is its bootstrap interval.
  CHECK(r.lstm.count == 3);
  CHECK(r.lstm.rmse_m.mean.mean == Approx(r.records[0].lstm.rmse_m).epsilon(1e-12));
  CHECK(r.lstm.rmse_m.mean.lower == Approx(r.records[0].lstm.rmse_m).epsilon(1e-12));
  CHECK(r.rmse_lstm_minus_cubic_m.mean < 0.0);
  CHECK(r.lstm_rmse_below_cubic == 3);
  // No leader: nothing to correct.
  CHECK(r.correction_outcomes[static_cast<int>(LearnedPlanOutcome::kLearned)] == 3);
  CHECK(r.driver_violations == 0);

  // A leader 10 m ahead (front to front) at the same speed: the Gipps distance at 20 m/s is
  // 18.5 m between centres, so the driver's change and the same learned plan fail the check
  // while the bodies overlap, no delay helps, and the cubic rejects the gap too.
  std::vector<NgsimTrack> close = tracks;
  for (NgsimTrack& t : close)
    for (NgsimRecord& rec : t.records) rec.gap_m = 10.0;
  const LearnedPlannerComparison c = CompareLearnedPlanner(close, m, o);
  REQUIRE(c.records.size() == 3);
  CHECK(c.driver_violations == 3);
  CHECK(c.correction_outcomes[static_cast<int>(LearnedPlanOutcome::kRejected)] == 3);
  CHECK(c.records[0].correction.undelayed.margin_m == Approx(c.records[0].driver_check.margin_m).margin(0.05));
  CHECK(c.records[0].correction.undelayed.margin_m < -8.0);

  // A plan twice as slow: a larger RMSE and a duration that says so.
  m.normalisation.output_mean.back() = 2.0 * e.duration_s;
  const LearnedPlannerComparison slow = CompareLearnedPlanner(tracks, m, o);
  CHECK(slow.records[0].lstm.duration_s == Approx(std::min(2.0 * e.duration_s, m.max_duration_s)).margin(1e-6));
  CHECK(slow.records[0].lstm.rmse_m > 0.3);
  CHECK(slow.records[0].lstm.peak_lat_acc_mps2 < 0.5 * r.records[0].lstm.peak_lat_acc_mps2);
}
