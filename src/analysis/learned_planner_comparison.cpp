#include "safelane/analysis/learned_planner_comparison.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>

#include "safelane/core/error.hpp"

namespace safelane {

LearnedPlannerComparisonOptions::LearnedPlannerComparisonOptions() { cubic.closed_loop = false; }

void LearnedPlannerComparisonOptions::Validate(const std::string& prefix) const {
  data.Validate(prefix + ".data");
  correction.Validate(prefix + ".correction");
  cubic.Validate(prefix + ".cubic");
  if (split < -1 || split > 2) throw InvalidParameter(prefix + ".split", "must be -1 (all), 0, 1 or 2");
  detail::RequirePositive(sample_step_s, prefix + ".sample_step_s");
  if (!(coverage > 0.0 && coverage < 1.0)) throw InvalidParameter(prefix + ".coverage", "must be in (0, 1)");
  if (bootstrap_resamples < 1) throw InvalidParameter(prefix + ".bootstrap_resamples", "must be at least 1");
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Linear interpolation of samples (t_i, y_i) (t increasing), held outside.
double Sampled(const std::vector<double>& t, const std::vector<double>& y, double at) {
  if (at <= t.front()) return y.front();
  if (at >= t.back()) return y.back();
  const std::size_t i = static_cast<std::size_t>(std::upper_bound(t.begin(), t.end(), at) - t.begin()) - 1;
  const double f = (at - t[i]) / (t[i + 1] - t[i]);
  return y[i] + f * (y[i + 1] - y[i]);
}

// Peak and RMS lateral acceleration and peak jerk of y(t) over [0, D], measured as the
// detector measures the drivers: samples every dt, held outside [0, D], Savitzky-Golay derivatives.
void MeasureComfort(const std::function<double(double)>& y, double duration_s, double dt, const SavitzkyGolayOptions& sg,
                    PlanFigures& out) {
  const int pad = sg.half_window + 1 + static_cast<int>(std::ceil(1.0 / dt));
  const int steps = static_cast<int>(std::ceil(duration_s / dt - 1e-9));
  std::vector<double> ts, ys;
  for (int i = -pad; i <= steps + pad; ++i) {
    const double t = i * dt;
    ts.push_back(t);
    ys.push_back(y(std::clamp(t, 0.0, duration_s)));
  }
  const std::vector<double> a = SavitzkyGolay(ys, dt, 2, sg);
  const std::vector<double> j = sg.order >= 3 ? SavitzkyGolay(ys, dt, 3, sg) : std::vector<double>(ys.size(), 0.0);
  double sa = 0.0;
  int n = 0;
  out.peak_lat_acc_mps2 = out.peak_lat_jerk_mps3 = 0.0;
  for (std::size_t i = 0; i < ts.size(); ++i) {
    if (ts[i] < -1e-9 || ts[i] > duration_s + 1e-9) continue;
    out.peak_lat_acc_mps2 = std::max(out.peak_lat_acc_mps2, std::abs(a[i]));
    out.peak_lat_jerk_mps3 = std::max(out.peak_lat_jerk_mps3, std::abs(j[i]));
    sa += a[i] * a[i];
    ++n;
  }
  out.rms_lat_acc_mps2 = std::sqrt(sa / std::max(1, n));
}

// The standardised outputs of a plan (for the loss's safety term).
nn::Matrix<double> OutputsOf(const std::vector<double>& f, const std::vector<double>& r, double D,
                             const LstmPlannerNormalisation& n) {
  const int K = static_cast<int>(f.size());
  nn::Matrix<double> z(2 * K + 1, 1);
  for (int k = 0; k < K; ++k) {
    z(k, 0) = (f[k] - n.output_mean[k]) / n.output_std[k];
    z(K + k, 0) = (r[k] - n.output_mean[K + k]) / n.output_std[K + k];
  }
  z(2 * K, 0) = (D - n.output_mean[2 * K]) / n.output_std[2 * K];
  return z;
}

FigureSummary Summarise(const std::vector<double>& v, const LearnedPlannerComparisonOptions& o) {
  FigureSummary s;
  s.mean = BootstrapMean(v, o.coverage, o.bootstrap_resamples, o.bootstrap_seed);
  s.median = Quantile(v, 0.5, NonFinite::kDrop, kNaN);
  return s;
}

PlannerSummary SummarisePlanner(const std::vector<LearnedPlannerRecord>& records, PlanFigures LearnedPlannerRecord::*who,
                                const LearnedPlannerComparisonOptions& o) {
  std::vector<double> rmse, dur, pa, ra, pj, sp;
  for (const LearnedPlannerRecord& r : records) {
    const PlanFigures& f = r.*who;
    if (!f.planned) continue;
    rmse.push_back(f.rmse_m);
    dur.push_back(f.duration_s);
    pa.push_back(f.peak_lat_acc_mps2);
    ra.push_back(f.rms_lat_acc_mps2);
    pj.push_back(f.peak_lat_jerk_mps3);
    sp.push_back(f.safety_penalty_m2);
  }
  PlannerSummary s;
  s.count = static_cast<int>(rmse.size());
  s.rmse_m = Summarise(rmse, o);
  s.duration_s = Summarise(dur, o);
  s.peak_lat_acc_mps2 = Summarise(pa, o);
  s.rms_lat_acc_mps2 = Summarise(ra, o);
  s.peak_lat_jerk_mps3 = Summarise(pj, o);
  s.safety_penalty_m2 = Summarise(sp, o);
  return s;
}

}  // namespace

LearnedPlannerComparison CompareLearnedPlanner(const std::vector<NgsimTrack>& tracks, const LstmLaneChangePlannerModel& model,
                                               const LearnedPlannerComparisonOptions& options) {
  LearnedPlannerComparisonOptions o = options;
  o.data.window_steps = model.architecture.window_steps;
  o.data.profile_points = model.architecture.profile_points;
  o.Validate();
  std::vector<int> ids;
  for (const NgsimTrack& t : tracks) ids.push_back(t.vehicle_id);
  const std::vector<Split> splits = SplitByVehicleId(ids, o.data.protocol);
  const double dt = o.sample_step_s;
  const SimultaneousTracks simultaneous(tracks, o.data.protocol.frame_period_s);
  LearnedPlannerComparison out;
  for (std::size_t ti = 0; ti < tracks.size(); ++ti) {
    if (o.split >= 0 && static_cast<int>(splits[ti]) != o.split) continue;
    if (tracks[ti].records.size() < 2) continue;
    const LateralTrack lt = ToLateralTrack(tracks[ti]);
    const DetectionResult d = DetectLaneChanges(lt, o.data.detector);
    const LaneChangeTrainingData ex = LaneChangeExamplesOfTrack(lt, static_cast<int>(splits[ti]), o.data, simultaneous.Of(ti));
    out.changes += ex.changes;
    out.without_window += ex.dropped_short_history;
    for (const LaneChangeExample& e : ex.examples) {
      const auto hit = std::find_if(d.changes.begin(), d.changes.end(), [&](const HumanLaneChange& c) { return c.start_time_s == e.start_time_s; });
      if (hit == d.changes.end()) throw std::logic_error("CompareLearnedPlanner: an example without its detected change");
      const HumanLaneChange& h = *hit;
      const double dir = h.direction > 0 ? 1.0 : -1.0;
      const double y0 = d.y_smooth_m[h.start_index];
      LearnedPlannerRecord r;
      r.vehicle_id = e.vehicle_id;
      r.start_time_s = e.start_time_s;
      r.direction = e.direction;
      r.lane_width_m = e.lane_width_m;
      r.leader = std::any_of(e.neighbours.begin(), e.neighbours.end(),
                             [](const LaneChangeNeighbour& n) { return n.lane == LaneChangeNeighbour::Lane::kSource; });
      // The driver: the smoothed track from the start, held after the end.
      const auto driver_y = [&](double t) {
        const double s = std::min(static_cast<double>(h.start_index) + std::min(t, e.duration_s) / lt.dt_s,
                                  static_cast<double>(lt.size() - 1));
        const std::size_t i = std::min(static_cast<std::size_t>(s), lt.size() - 2);
        const double f = s - static_cast<double>(i);
        return dir * (d.y_smooth_m[i] + f * (d.y_smooth_m[i + 1] - d.y_smooth_m[i]) - y0);
      };
      r.driver.planned = true;
      r.driver.duration_s = e.duration_s;
      r.driver.peak_lat_acc_mps2 = h.peak_lat_acc_mps2;
      r.driver.rms_lat_acc_mps2 = h.rms_lat_acc_mps2;
      r.driver.peak_lat_jerk_mps3 = h.peak_lat_jerk_mps3;
      r.driver.safety_penalty_m2 =
          SafetyPenalty<double>(OutputsOf(e.lateral_fraction, e.longitudinal_residual_m, e.duration_s, model.normalisation), {&e},
                                model.normalisation, model.safety.AsPlanned(), nullptr);
      // The cubic plan of the existing comparison.
      const PlannedComparison pc = ComparePlanned(lt, h, o.cubic);
      r.cubic_status = pc.status;
      r.cubic_gap_rejected_with_leader = pc.gap_rejected_with_leader;
      std::vector<double> ct, cy;
      if (pc.planned) {
        for (const ComparisonSample& p : pc.planned_path) {
          ct.push_back(p.t_s);
          cy.push_back(dir * (p.y_m - y0));
        }
        r.cubic.planned = true;
        r.cubic.duration_s = pc.plan.duration_s;
        r.cubic.safety_penalty_m2 = kNaN;
      }
      const auto cubic_y = [&](double t) { return Sampled(ct, cy, t); };
      // The LSTM plan.
      const LearnedLaneChangePlan lp = PlanWithLstm(model, e);
      const auto lstm_y = [&](double t) { return e.lane_width_m * lp.LateralFraction(t); };
      r.lstm.planned = true;
      r.lstm.duration_s = lp.duration_s;
      r.lstm.safety_penalty_m2 =
          SafetyPenalty<double>(OutputsOf(lp.lateral_fraction, lp.longitudinal_residual_m, lp.duration_s, model.normalisation), {&e},
                                model.normalisation, model.safety.AsPlanned(), nullptr);
      // The rule-based check and correction against the recorded leader, and the driver's own check.
      const ComparisonScene scene = SceneOfChange(lt, h, o.cubic);
      const LaneChangePlanner fallback(LaneChangePlannerParameters{}, DefaultSafeDistanceModel(), scene.road);
      r.correction = CorrectLearnedPlan(lp, scene.request, scene.leader, fallback, o.correction);
      LearnedLaneChangePlan own;
      own.duration_s = e.duration_s;
      own.lateral_fraction = e.lateral_fraction;
      own.longitudinal_residual_m = e.longitudinal_residual_m;
      r.driver_check = CheckLearnedPlan(own, scene.request, scene.road, scene.leader, fallback.safe_distance_model(), 0.0, o.correction);
      ++out.correction_outcomes[static_cast<int>(r.correction.outcome)];
      if (r.driver_check.margin_m < 0.0) ++out.driver_violations;
      // Profiles, RMSE and comfort.
      const auto rmse = [&](const std::function<double(double)>& y, double duration) {
        const int n = static_cast<int>(std::ceil(std::max(duration, e.duration_s) / dt - 1e-9));
        double s = 0.0;
        for (int i = 0; i <= n; ++i) {
          const double err = y(i * dt) - driver_y(i * dt);
          s += err * err;
        }
        return std::sqrt(s / (n + 1));
      };
      r.lstm.rmse_m = rmse(lstm_y, lp.duration_s);
      MeasureComfort(lstm_y, lp.duration_s, dt, o.data.detector.smoothing, r.lstm);
      if (r.cubic.planned) {
        r.cubic.rmse_m = rmse(cubic_y, r.cubic.duration_s);
        MeasureComfort(cubic_y, r.cubic.duration_s, dt, o.data.detector.smoothing, r.cubic);
      }
      const double longest = std::max({e.duration_s, lp.duration_s, r.cubic.planned ? r.cubic.duration_s : 0.0});
      for (int i = 0; i * dt <= longest + 1e-9; ++i) {
        const double t = i * dt;
        r.t_s.push_back(t);
        r.driver_y_m.push_back(driver_y(t));
        r.lstm_y_m.push_back(lstm_y(t));
        r.cubic_y_m.push_back(r.cubic.planned ? cubic_y(t) : kNaN);
      }
      out.records.push_back(std::move(r));
    }
  }
  out.driver = SummarisePlanner(out.records, &LearnedPlannerRecord::driver, o);
  out.cubic = SummarisePlanner(out.records, &LearnedPlannerRecord::cubic, o);
  out.lstm = SummarisePlanner(out.records, &LearnedPlannerRecord::lstm, o);
  out.cubic_planned = out.cubic.count;
  std::vector<double> diff;
  for (const LearnedPlannerRecord& r : out.records)
    if (r.cubic.planned) {
      diff.push_back(r.lstm.rmse_m - r.cubic.rmse_m);
      if (r.lstm.rmse_m < r.cubic.rmse_m) ++out.lstm_rmse_below_cubic;
    }
  out.rmse_lstm_minus_cubic_m = BootstrapMean(diff, o.coverage, o.bootstrap_resamples, o.bootstrap_seed);
  return out;
}

}  // namespace safelane
