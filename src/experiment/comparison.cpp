#include "experiment/metrics_json.hpp"
#include "sim/episode_json.hpp"
#include "safelane/experiment/comparison.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "safelane/core/checksum.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/io.hpp"
#include "safelane/core/statistics.hpp"
#include "experiment/config_json.hpp"
#include "experiment/variant_json.hpp"
#include "safelane/core/version.hpp"
#include "safelane/prediction/model.hpp"
#include "safelane/safety/risk.hpp"
#include "safelane/safety/safe_distance_model.hpp"
#include "safelane/safety/surrogate.hpp"
#include "safelane/sim/oracle_predictor.hpp"

namespace safelane {

namespace {

/// Rows of one recorded instant: the ego first, then the agents (RunEpisode's order).
struct Instant {
  std::size_t begin = 0, end = 0;
};

std::vector<Instant> SplitByTime(const std::vector<RecordRow>& rows) {
  std::vector<Instant> out;
  for (std::size_t i = 0; i < rows.size();) {
    std::size_t j = i + 1;
    while (j < rows.size() && rows[j].t_s == rows[i].t_s) ++j;
    out.push_back({i, j});
    i = j;
  }
  return out;
}

VehicleGeometry GeometryOf(const Scenario& s, int id) {
  for (const AgentSpec& a : s.agents)
    if (a.id == id) return AgentVehicle::For(a.type).geometry;
  return VehicleParameters::Bmw320i().geometry;
}

// Completion, reversals and outcome of the scenario's lane change (EpisodeMetrics), from the
// ego's lane (its centre's) and position at each step and the decision layer's record.
void LaneChangeMetrics(const Scenario& scenario, const Highway& road, double centre_tolerance_m,
                       const std::vector<StepRecord>& steps, int aborts, EpisodeMetrics& m) {
  const int source = scenario.ego.lane, target = scenario.ego.target_lane;
  m.lane_change_needed = target != source;
  if (!m.lane_change_needed || steps.empty()) return;
  double settled_at = std::numeric_limits<double>::quiet_NaN();  // start of the present stay, near the centre
  bool in_target = false, started = false;
  for (const StepRecord& s : steps) {
    const bool now_in = s.lane == target;
    if (in_target && !now_in) ++m.lane_change_reversals;
    if (!now_in) settled_at = std::numeric_limits<double>::quiet_NaN();
    if (now_in && !std::isfinite(settled_at) && s.t_s >= scenario.ego.target_lane_time_s &&
        std::abs(s.ego.y_m - road.LaneCenterY(target)) < centre_tolerance_m)
      settled_at = s.t_s;
    in_target = now_in;
    started = started || s.decision_rule == "started";
  }
  m.lane_change_completion_s = settled_at - scenario.ego.target_lane_time_s;  // NaN unless settled
  m.lane_change_completed = std::isfinite(m.lane_change_completion_s);
  if (m.lane_change_completed) m.lane_change_outcome = "completed";
  else if (in_target || steps.back().decision == "changing") m.lane_change_outcome = "unfinished";
  else if (m.lane_change_reversals > 0) m.lane_change_outcome = "reversed";
  else if (aborts > 0) m.lane_change_outcome = "aborted";
  else m.lane_change_outcome = started ? "unfinished" : "not-started";
}

// RMS jerk and chatter of the applied acceleration command (EpisodeMetrics::rms_jerk_mps3,
// jerk_sign_changes_per_s, accel_second_difference_rms_mps2), jerk by differences between periods.
void CommandSmoothness(const std::vector<StepRecord>& steps, double dt, EpisodeMetrics& m) {
  int sign_changes = 0, last_sign = 0;
  double jerk_sq = 0.0, d2_sq = 0.0;
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const double jerk = (steps[k].command.accel_mps2 - steps[k - 1].command.accel_mps2) / dt;
    jerk_sq += jerk * jerk;
    const int sign = jerk > kChatterDeadband_mps3 ? 1 : jerk < -kChatterDeadband_mps3 ? -1 : 0;
    if (sign != 0 && last_sign != 0 && sign != last_sign) ++sign_changes;
    if (sign != 0) last_sign = sign;
    if (k + 1 < steps.size()) {
      const double d2 = steps[k + 1].command.accel_mps2 - 2.0 * steps[k].command.accel_mps2 + steps[k - 1].command.accel_mps2;
      d2_sq += d2 * d2;
    }
  }
  const double duration = steps.size() > 1 ? steps.back().t_s - steps.front().t_s : 0.0;
  m.rms_jerk_mps3 = steps.size() > 1 ? std::sqrt(jerk_sq / (steps.size() - 1)) : 0.0;
  m.jerk_sign_changes_per_s = duration > 0 ? sign_changes / duration : 0.0;
  m.accel_second_difference_rms_mps2 = steps.size() > 2 ? std::sqrt(d2_sq / (steps.size() - 2)) : 0.0;
}

// Distance, time lost against the desired speed, and the braking onset after the leader's
// scripted brake event (EpisodeMetrics).
void EfficiencyMetrics(const Scenario& scenario, const std::vector<StepRecord>& steps, EpisodeMetrics& m) {
  if (steps.size() < 2) return;
  const double duration = steps.back().t_s - steps.front().t_s;
  m.distance_m = steps.back().ego.x_m - steps.front().ego.x_m;
  m.time_lost_s = duration - m.distance_m / scenario.ego.desired_speed_mps;
  for (const ScriptedEvent& e : scenario.events) {
    if (e.kind != ScriptedEvent::Kind::kBrake) continue;
    // The event counts when the braking vehicle was the ego's leader when it began to brake.
    const auto at_event = std::find_if(steps.begin(), steps.end(), [&](const StepRecord& s) { return s.t_s >= e.time_s - 1e-9; });
    if (at_event == steps.end() || at_event->relevant_id != e.agent_id) continue;
    const auto braking = [](const StepRecord& s) { return s.command.accel_mps2 <= -kBrakingOnsetDecel_mps2; };
    auto onset = std::find_if(at_event, steps.end(), braking);
    if (onset == steps.end()) break;
    while (onset != steps.begin() && braking(*(onset - 1))) --onset;  // braking that began before the event
    m.braking_onset_delay_s = onset->t_s - e.time_s;
    break;
  }
}

}  // namespace

void ComparisonOptions::Validate(const std::string& prefix) const {
  if (models != "sim" && models != "ngsim")
    throw InvalidParameter(prefix + ".models", "expected \"sim\" or \"ngsim\", got \"" + models + "\"");
  controller.Validate(prefix + ".controller");
  detail::RequirePositive(lane_centre_tolerance_m, prefix + ".lane_centre_tolerance_m");
  oracle.Validate(prefix + ".oracle");
}

std::string VariantPredictorName(const std::string& variant, const std::string& models) {
  ComparisonOptions o;
  o.models = models;
  return ParseVariantSpec(variant, o).predictor;
}

MpcController::PredictorFactory VariantPredictorFactory(const std::string& variant, const std::string& models,
                                                        const OracleOptions& oracle) {
  ComparisonOptions o;
  o.models = models;
  o.oracle = oracle;
  return MakeVariantPredictorFactory(ParseVariantSpec(variant, o), o);
}

namespace {

// An episode's recording and the controller's log, as every step's measures read them.
struct Recording {
  const std::vector<RecordRow>& rows;
  const std::vector<Instant>& instants;
  const std::vector<MpcStepLog>& log;
  const std::unordered_map<int, VehicleGeometry>& geometry;  ///< by agent id
  VehicleGeometry ego_geometry;
  const SafeDistanceModel& safe_distance;
  double dt;
};

// The actual traffic at step k, from the recording: the applied command, the relevant vehicle
// (nearest ahead while laterally overlapping the ego) with gap, TTC, THW and DRAC, and the RAI.
void MeasureTraffic(const Recording& r, std::size_t k, StepRecord& s) {
  const Instant& in = r.instants[k];
  const RecordRow& ego_row = r.rows[in.begin];
  s.t_s = ego_row.t_s;
  s.lane = ego_row.lane;
  s.ego = r.log[k].ego;  // the full plant state (body velocities included) the controller saw at t_k
  // The command applied over [t_k, t_k+1] is recorded with the next instant's steering;
  // the controller's own output is in the log (solve stats) and in the next row.
  if (k + 1 < r.instants.size()) {
    s.command.steering_rad = r.rows[r.instants[k + 1].begin].steering_rad;
    s.command.accel_mps2 = r.rows[r.instants[k + 1].begin].point.accel_mps2;
  }
  std::vector<VehicleTrack> actual;
  double best_gap = kNoLeaderGap;
  const RecordRow* leader_row = nullptr;
  VehicleGeometry leader_geometry;
  const TrajectoryPoint ego_point = ego_row.point;
  for (std::size_t i = in.begin + 1; i < in.end; ++i) {
    const RecordRow& row = r.rows[i];
    VehicleTrack track;
    track.id = row.id;
    const auto known = r.geometry.find(row.id);
    track.geometry = known != r.geometry.end() ? known->second : VehicleParameters::Bmw320i().geometry;
    track.trajectory.Append(row.point);
    const double dx = row.point.x_m - ego_point.x_m;
    const double overlap = 0.5 * (track.geometry.width_m + r.ego_geometry.width_m);
    if (dx > 0 && std::abs(row.point.y_m - ego_point.y_m) < overlap) {
      const double gap = dx - 0.5 * (track.geometry.length_m + r.ego_geometry.length_m);
      if (gap < best_gap) {
        best_gap = gap;
        s.relevant_id = row.id;
        leader_row = &row;
        leader_geometry = track.geometry;
        const double closing = ego_point.speed_mps - row.point.speed_mps;
        s.gap_m = gap;
        s.ttc_s = closing > 0 ? std::max(gap, 0.0) / closing : std::numeric_limits<double>::infinity();
      }
    }
    actual.push_back(std::move(track));
  }
  if (leader_row) {
    const SurrogateSample sur = SurrogateAt(s.t_s, ego_point, r.ego_geometry, leader_row->point, leader_geometry);
    s.thw_s = sur.thw_s;
    s.drac_mps2 = sur.drac_mps2;
  }
  const RiskSample risk = RiskAt(s.t_s, ego_point, r.ego_geometry, actual, r.safe_distance);
  s.rai_gap_actual = risk.rai_gap;
  s.rai_field_actual = risk.rai_field;
}

// The controller's side of a step: its solve, warm start, decision and predicted risk.
void CopyControllerLog(const MpcStepLog& l, StepRecord& s) {
  s.rai_gap_predicted = l.rai_gap_predicted;
  s.rai_field_predicted = l.rai_field_predicted;
  s.solve_ms = 1e3 * l.stats.wall_time_s;
  s.iterations = l.stats.iterations;
  s.attempts = l.stats.attempts;
  s.obstacles_in_nlp = l.stats.obstacles_in_nlp;
  s.obstacles_omitted = l.stats.obstacles_omitted;
  s.followers_ignored = l.followers_ignored;
  s.reference_speed_mps = l.reference_speed_mps;
  s.last_start = l.stats.reference_started ? "reference" : l.stats.multipliers_warm_started ? "primal-dual" : l.stats.warm_started ? "primal" : "cold";
  s.mpc_status = ToString(l.stats.status);
  s.fallback = ToString(l.stats.fallback);
  s.decision = l.decision;
  s.decision_rule = l.decision_rule;
}

// The forecast made at step k against what happened at t_k + j dt: the step's mean displacement
// error (NaN when no forecast point has a later recording), and the errors at each track's
// horizon end appended to `final_errors`.
void ForecastErrors(const Recording& r, std::size_t k, StepRecord& s, std::vector<double>& final_errors) {
  double ade = 0.0;
  int ade_n = 0;
  for (const VehicleTrack& p : r.log[k].predictions) {
    const long horizon_end = p.trajectory.empty() ? 0 : std::lround((p.trajectory.end_time_s() - s.t_s) / r.dt);
    for (const TrajectoryPoint& q : p.trajectory.points()) {
      const long j = std::lround((q.t_s - s.t_s) / r.dt);
      if (j < 1 || k + j >= r.instants.size()) continue;
      const Instant& later = r.instants[k + j];
      for (std::size_t i = later.begin + 1; i < later.end; ++i)
        if (r.rows[i].id == p.id) {
          const double err = std::hypot(r.rows[i].point.x_m - q.x_m, r.rows[i].point.y_m - q.y_m);
          ade += err;
          ++ade_n;
          if (j == horizon_end) final_errors.push_back(err);
          break;
        }
    }
  }
  if (ade_n > 0) s.prediction_ade_m = ade / ade_n;
}

// The step's share of the episode's extremes, sums (divided later) and fault counts.
void AccumulateStep(const StepRecord& s, const MpcStepLog& l, EpisodeMetrics& m) {
  m.max_rai_gap = std::max(m.max_rai_gap, s.rai_gap_actual);
  m.mean_rai_gap += s.rai_gap_actual;
  m.max_rai_field = std::max(m.max_rai_field, s.rai_field_actual);
  m.mean_rai_field += s.rai_field_actual;
  m.max_rai_gap_predicted = std::max(m.max_rai_gap_predicted, s.rai_gap_predicted);
  m.mean_rai_gap_predicted += s.rai_gap_predicted;
  if (std::isfinite(s.gap_m)) m.min_gap_m = std::min(m.min_gap_m, s.gap_m);
  m.min_ttc_s = std::min(m.min_ttc_s, s.ttc_s);
  m.min_thw_s = std::min(m.min_thw_s, s.thw_s);
  m.max_drac_mps2 = std::max(m.max_drac_mps2, s.drac_mps2);
  if (l.stats.fallback != MpcFallback::kNone) {
    ++m.fallbacks;
    ++m.fallback_kinds[ToString(l.stats.fallback)];
  }
  if (!IsSolved(l.stats.status)) {
    ++m.unsolved;
    ++m.mpc_faults[ToString(l.stats.status)];
  }
  if (l.prediction_faults > 0) ++m.prediction_fault_steps;
}

double Mean(const std::vector<double>& v) {
  double sum = 0;
  for (double x : v) sum += x;
  return sum / v.size();
}

// The episode's summaries of its steps: means, the forecast errors, the solve-time quantiles and
// deadline counts (the control period is the scenario's step).
void SummariseSteps(const std::vector<StepRecord>& steps, double speed_sum, const std::vector<double>& final_errors,
                    double dt, EpisodeMetrics& m) {
  // Longitudinal deceleration of the applied acceleration command (the plant holds it); its
  // jerk and chatter: CommandSmoothness.
  for (const StepRecord& s : steps) m.max_decel_mps2 = std::max(m.max_decel_mps2, -s.command.accel_mps2);
  const double n = std::max<std::size_t>(steps.size(), 1);
  m.mean_rai_gap /= n;
  m.mean_rai_field /= n;
  m.mean_rai_gap_predicted /= n;
  m.mean_speed_mps = speed_sum / n;
  std::vector<double> ade_all, solve_ms, iterations;
  for (const StepRecord& s : steps) {
    if (std::isfinite(s.prediction_ade_m)) ade_all.push_back(s.prediction_ade_m);
    solve_ms.push_back(s.solve_ms);
    iterations.push_back(s.iterations);
  }
  if (!ade_all.empty()) m.prediction_ade_m = Mean(ade_all);
  if (!final_errors.empty()) m.prediction_fde_m = Mean(final_errors);
  // Solve times and iteration counts are always finite; an episode without MPC solves has no median (NaN).
  constexpr double kNoSolves = std::numeric_limits<double>::quiet_NaN();
  m.solve_ms_median = Quantile(solve_ms, 0.5, NonFinite::kKeep, kNoSolves);
  m.solve_ms_p99 = Quantile(solve_ms, 0.99, NonFinite::kKeep, kNoSolves);
  m.solve_ms_max = solve_ms.empty() ? 0.0 : *std::max_element(solve_ms.begin(), solve_ms.end());
  m.solve_ms_p999 = Quantile(solve_ms, 0.999, NonFinite::kKeep, kNoSolves);
  const double period_ms = 1e3 * dt;
  m.steps_over_half_period = static_cast<int>(std::count_if(solve_ms.begin(), solve_ms.end(), [&](double t) { return t > 0.5 * period_ms; }));
  m.steps_over_period = static_cast<int>(std::count_if(solve_ms.begin(), solve_ms.end(), [&](double t) { return t > period_ms; }));
  m.iterations_median = Quantile(iterations, 0.5, NonFinite::kKeep, kNoSolves);
  if (!steps.empty()) {
    const auto hardest = std::max_element(steps.begin(), steps.end(),
                                          [](const StepRecord& a, const StepRecord& b) { return a.iterations < b.iterations; });
    const auto slowest = std::max_element(steps.begin(), steps.end(),
                                          [](const StepRecord& a, const StepRecord& b) { return a.solve_ms < b.solve_ms; });
    m.iterations_max = hardest->iterations;
    m.iterations_max_t_s = hardest->t_s;
    m.slowest_step_t_s = slowest->t_s;
  }
}

// How closely the MPC drove the lane change's reference (EpisodeMetrics::lane_change_tracking_*).
void TrackingError(const std::vector<MpcStepLog>& log, EpisodeMetrics& m) {
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (const MpcStepLog& l : log) {
    if (!std::isfinite(l.reference_y_m)) continue;
    const double e = l.ego.y_m - l.reference_y_m;
    sum += e * e;
    worst = std::max(worst, std::abs(e));
    ++n;
  }
  if (n == 0) return;
  m.lane_change_tracking_rms_m = std::sqrt(sum / n);
  m.lane_change_tracking_max_m = worst;
}

}  // namespace

// Phases: every step measured from the recording and the controller's log, then the episode's
// summaries (risk, forecasts, solves, lane change, command smoothness, efficiency).
MeasuredEpisode MeasureEpisode(const Scenario& scenario, const EpisodeResult& episode, const std::vector<MpcStepLog>& log,
                               int lane_change_aborts, const ComparisonOptions& options) {
  const std::vector<Instant> instants = SplitByTime(episode.rows);
  std::unordered_map<int, VehicleGeometry> geometry;
  for (const AgentSpec& a : scenario.agents) geometry[a.id] = GeometryOf(scenario, a.id);
  const auto safe_distance = DefaultSafeDistanceModel();
  const Recording recording{episode.rows, instants, log, geometry, scenario.EgoVehicle().geometry,
                            *safe_distance, scenario.time_step_s};

  MeasuredEpisode out;
  EpisodeMetrics& m = out.metrics;
  std::vector<double> final_errors;
  double speed_sum = 0.0;
  for (std::size_t k = 0; k < recording.log.size() && k < instants.size(); ++k) {
    StepRecord s;
    MeasureTraffic(recording, k, s);
    CopyControllerLog(recording.log[k], s);
    ForecastErrors(recording, k, s, final_errors);
    AccumulateStep(s, recording.log[k], m);
    speed_sum += episode.rows[instants[k].begin].point.speed_mps;
    out.steps.push_back(std::move(s));
  }
  m.collision = episode.ego_collided;
  TrackingError(recording.log, m);
  SummariseSteps(out.steps, speed_sum, final_errors, scenario.time_step_s, m);
  m.lane_change_aborts = lane_change_aborts;
  LaneChangeMetrics(scenario, Highway(scenario.road), options.lane_centre_tolerance_m, out.steps, lane_change_aborts, m);
  CommandSmoothness(out.steps, scenario.time_step_s, m);
  EfficiencyMetrics(scenario, out.steps, m);
  m.termination = episode.termination;
  m.left_road = episode.left_road;
  m.wall_s = episode.wall_s;
  m.realtime_factor = episode.wall_s > 0 ? episode.simulated_s / episode.wall_s : 0.0;
  return out;
}

VariantRun RunVariant(const Scenario& scenario, const std::string& variant, const ComparisonOptions& options) {
  options.Validate();
  return RunVariant(scenario, ParseVariantSpec(variant, options), options);
}

// The episode run with the variant's predictor (the same MPC and decision layer for every
// variant), then measured (MeasureEpisode).
VariantRun RunVariant(const Scenario& scenario, const VariantSpec& variant, const ComparisonOptions& options) {
  options.Validate();
  VariantRun run;
  run.variant = variant.name;
  run.predictor = variant.predictor;
  run.spec = variant;
  MpcController controller(MakeVariantPredictorFactory(variant, options), run.predictor, options.controller);
  EpisodeOptions eo = options.episode;
  eo.record = true;
  run.episode = RunEpisode(scenario, controller, eo);
  MeasuredEpisode measured = MeasureEpisode(scenario, run.episode, controller.log(), controller.aborts(), options);
  run.steps = std::move(measured.steps);
  run.metrics = std::move(measured.metrics);
  run.log = controller.TakeLog();  // moved, not copied: every step's forecasts and plan
  return run;
}

nlohmann::json VariantSpecJson(const VariantSpec& v) {
  const auto text = [](const std::string& s) { return s.empty() ? nlohmann::json(nullptr) : nlohmann::json(s); };
  return {{"name", v.name},
          {"spec", v.spec},
          {"kind", ToString(v.kind)},
          {"predictor", v.predictor},
          {"model_file", text(v.model_file)},
          {"model_sha256", text(v.model_sha256)}};
}

nlohmann::json LcPlannerModelJson(const ComparisonOptions& options) {
  const LaneChangeDecisionOptions& d = options.controller.decision;
  if (d.lane_change_planner != LaneChangePlannerKind::kLstm) return nullptr;
  const std::string file = FindModelFile(d.lc_planner_model);
  return {{"name", d.lc_planner_model},
          {"file", std::filesystem::path(file).filename().string()},
          {"sha256", FileSha256Hex(file)}};
}

nlohmann::json MetricsJson(const EpisodeMetrics& m) {
  auto num = [](double v) -> nlohmann::json { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  return {{"collision", m.collision},
          {"max_rai_gap", m.max_rai_gap},
          {"mean_rai_gap", m.mean_rai_gap},
          {"max_rai_field", m.max_rai_field},
          {"mean_rai_field", m.mean_rai_field},
          {"max_rai_gap_predicted", m.max_rai_gap_predicted},
          {"mean_rai_gap_predicted", m.mean_rai_gap_predicted},
          {"min_gap_m", num(m.min_gap_m)},
          {"min_ttc_s", num(m.min_ttc_s)},
          {"max_decel_mps2", m.max_decel_mps2},
          {"rms_jerk_mps3", m.rms_jerk_mps3},
          {"lane_change_completion_s", num(m.lane_change_completion_s)},
          {"lane_change_needed", m.lane_change_needed},
          {"lane_change_completed", m.lane_change_completed},
          {"lane_change_reversals", m.lane_change_reversals},
          {"lane_change_outcome", m.lane_change_outcome},
          {"lane_change_tracking_rms_m", num(m.lane_change_tracking_rms_m)},
          {"lane_change_tracking_max_m", num(m.lane_change_tracking_max_m)},
          {"min_thw_s", num(m.min_thw_s)},
          {"max_drac_mps2", num(m.max_drac_mps2)},
          {"time_lost_s", m.time_lost_s},
          {"distance_m", m.distance_m},
          {"braking_onset_delay_s", num(m.braking_onset_delay_s)},
          {"jerk_sign_changes_per_s", m.jerk_sign_changes_per_s},
          {"accel_second_difference_rms_mps2", m.accel_second_difference_rms_mps2},
          {"mean_speed_mps", m.mean_speed_mps},
          {"prediction_ade_m", num(m.prediction_ade_m)},
          {"prediction_fde_m", num(m.prediction_fde_m)},
          {"solve_ms_median", m.solve_ms_median},
          {"solve_ms_p99", m.solve_ms_p99},
          {"solve_ms_max", m.solve_ms_max},
          {"solve_ms_p999", num(m.solve_ms_p999)},
          {"steps_over_half_period", m.steps_over_half_period},
          {"steps_over_period", m.steps_over_period},
          {"iterations_median", m.iterations_median},
          {"iterations_max", m.iterations_max},
          {"iterations_max_t_s", num(m.iterations_max_t_s)},
          {"slowest_step_t_s", num(m.slowest_step_t_s)},
          {"fallbacks", m.fallbacks},
          {"unsolved", m.unsolved},
          {"lane_change_aborts", m.lane_change_aborts},
          {"termination", m.termination},
          {"left_road", m.left_road},
          {"mpc_faults", m.mpc_faults},
          {"fallback_kinds", m.fallback_kinds},
          {"prediction_fault_steps", m.prediction_fault_steps},
          {"wall_s", m.wall_s},
          {"realtime_factor", m.realtime_factor}};
}

void WriteForecastsCsv(const std::string& path, const std::vector<MpcStepLog>& log) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << "t_s,id,t_forecast_s,x_m,y_m,heading_rad,speed_mps\n";
    char buf[256];
    for (const MpcStepLog& l : log)
      for (const VehicleTrack& track : l.predictions)
        for (const TrajectoryPoint& p : track.trajectory.points()) {
          std::snprintf(buf, sizeof buf, "%.10g,%d,%.10g,%.10g,%.10g,%.8g,%.8g\n", l.t_s, track.id, p.t_s, p.x_m, p.y_m,
                        p.heading_rad, p.speed_mps);
          os << buf;
        }
  });
}

void WritePlanCsv(const std::string& path, const std::vector<MpcStepLog>& log) {
  WriteFileAtomically(path, [&](std::ostream& os) {
    os << "t_s,k,t_plan_s,x_m,y_m,heading_rad,vx_mps,vy_mps,yaw_rate_radps,steering_rad,accel_mps2,mpc_status,fallback\n";
    char buf[384];
    for (const MpcStepLog& l : log) {
      const Eigen::Index stages = std::min<Eigen::Index>(l.plan_times_s.size(), l.plan_states.rows());
      const std::string status = ToString(l.stats.status), fallback = ToString(l.stats.fallback);
      for (Eigen::Index k = 0; k < stages; ++k) {
        const auto x = l.plan_states.row(k);
        int n = std::snprintf(buf, sizeof buf, "%.10g,%d,%.10g,%.10g,%.10g,%.8g,%.8g,%.8g,%.8g,", l.t_s, static_cast<int>(k),
                              l.plan_times_s(k), x(DynamicBicycle::kX), x(DynamicBicycle::kY), x(DynamicBicycle::kPsi),
                              x(DynamicBicycle::kVx), x(DynamicBicycle::kVy), x(DynamicBicycle::kR));
        if (k < l.plan_inputs.rows())
          n += std::snprintf(buf + n, sizeof buf - n, "%.8g,%.8g", l.plan_inputs(k, 0), l.plan_inputs(k, 1));
        else
          n += std::snprintf(buf + n, sizeof buf - n, ",");
        std::snprintf(buf + n, sizeof buf - n, ",%s,%s\n", status.c_str(), fallback.c_str());
        os << buf;
      }
    }
  });
}

void WriteVariantOutputs(const std::string& dir, const Scenario& scenario, const VariantRun& run,
                         const ComparisonOptions& options) {
  std::filesystem::create_directories(dir);
  WriteFileAtomically(dir + "/timeseries.csv", [&](std::ostream& os) {
    os << "t_s,x_m,y_m,heading_rad,vx_mps,vy_mps,lane,steering_rad,accel_mps2,rai_gap_actual,rai_gap_predicted,"
          "rai_field_actual,rai_field_predicted,relevant_id,gap_m,ttc_s,solve_ms,iterations,mpc_status,fallback,"
          "decision,prediction_ade_m,attempts,last_start,obstacles_in_nlp,obstacles_omitted,reference_speed_mps,"
          "decision_rule,thw_s,drac_mps2,followers_ignored\n";
    char buf[768];
    for (const StepRecord& s : run.steps) {
      std::snprintf(buf, sizeof buf,
                    "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%d,%.10g,%.10g,%.6g,%.6g,%.6g,%.6g,%d,%.10g,%.6g,%.4f,%d,%s,%s,%s,%.6g,%d,%s,%d,%d,%.6g,%s,%.6g,%.6g,%d\n",
                    s.t_s, s.ego.x_m, s.ego.y_m, s.ego.heading_rad, s.ego.vx_mps, s.ego.vy_mps, s.lane,
                    s.command.steering_rad, s.command.accel_mps2, s.rai_gap_actual, s.rai_gap_predicted,
                    s.rai_field_actual, s.rai_field_predicted, s.relevant_id, s.gap_m, s.ttc_s, s.solve_ms,
                    s.iterations, s.mpc_status.c_str(), s.fallback.c_str(), s.decision.c_str(), s.prediction_ade_m, s.attempts, s.last_start.c_str(),
                    s.obstacles_in_nlp, s.obstacles_omitted, s.reference_speed_mps, s.decision_rule.c_str(), s.thw_s,
                    s.drac_mps2, s.followers_ignored);
      os << buf;
    }
  });
  WriteEpisodeCsv(dir + "/agents.csv", run.episode);
  WriteForecastsCsv(dir + "/forecasts.csv", run.log);
  WritePlanCsv(dir + "/plan.csv", run.log);
  nlohmann::json j = EpisodeSummaryJson(scenario, run.episode);
  j["variant"] = run.variant;
  j["predictor"] = run.predictor;
  j["variant_spec"] = VariantSpecJson(run.spec);
  j["models"] = options.models;
  j["config"] = {{"closed_loop", ConfigToJson(options)}};  // docs/configuration.md: --config this file reruns it
  // With a wall-clock limit on the MPC the run depends on the machine's speed (the steps it cut
  // short: metrics.mpc_faults.time_limit and the time series' mpc_status).
  j["depends_on_wall_clock"] = options.controller.mpc.ipopt.DependsOnWallClock();
  j["metrics"] = MetricsJson(run.metrics);
  WriteFileAtomically(dir + "/summary.json", [&](std::ostream& os) { os << j.dump(2) << '\n'; });
}

}  // namespace safelane
