#include "safelane/analysis/gap_sweep.hpp"

#include <algorithm>
#include <cmath>

#include "safelane/core/error.hpp"
#include "safelane/core/highway.hpp"

namespace safelane {

void GapSweepScene::Validate(const std::string& prefix) const {
  detail::RequirePositive(ego_speed_mps, prefix + ".ego_speed_mps");
  const std::pair<const char*, const SweepVehicle*> v[] = {{".lead", &lead}, {".lag", &lag}, {".leader", &leader}};
  for (const auto& [name, p] : v) {
    detail::RequireNonNegative(p->gap_m, prefix + name + ".gap_m");
    detail::RequireFinite(p->relative_speed_mps, prefix + name + ".relative_speed_mps");
    if (p->present && ego_speed_mps + p->relative_speed_mps < 0.0)
      throw InvalidParameter(prefix + name + ".relative_speed_mps", "gives a negative speed");
  }
  ego_geometry.Validate(prefix + ".ego_geometry");
  other_geometry.Validate(prefix + ".other_geometry");
}

void GapSweepOptions::Validate(const std::string& prefix) const {
  base.Validate(prefix + ".base");
  planner.Validate(prefix + ".planner");
  rai.Validate(prefix + ".rai");
  if (gaps_m.empty()) throw InvalidParameter(prefix + ".gaps_m", "must not be empty");
  if (relative_speeds_mps.empty()) throw InvalidParameter(prefix + ".relative_speeds_mps", "must not be empty");
  for (double g : gaps_m) detail::RequireNonNegative(g, prefix + ".gaps_m[]");
  for (double v : relative_speeds_mps) {
    detail::RequireFinite(v, prefix + ".relative_speeds_mps[]");
    if (base.ego_speed_mps + v < 0.0)
      throw InvalidParameter(prefix + ".relative_speeds_mps[]", "gives a negative speed");
  }
  for (const std::string& s : sweeps)
    if (s != "lead" && s != "lag" && s != "leader")
      throw InvalidParameter(prefix + ".sweeps", "unknown sweep '" + s + "' (lead, lag, leader)");
}

namespace {

constexpr double kEgoLane = 2, kTargetLane = 3;

constexpr double kOtherSampleStep_s = 0.1;  // samples of the other vehicles' constant-speed tracks

}  // namespace

GapSweepCell EvaluateGapScene(const GapSweepScene& scene, const LaneChangePlanner& planner, const RaiParameters& rai) {
  scene.Validate();
  const Highway& road = planner.highway();
  const double v = scene.ego_speed_mps;
  const double half = 0.5 * (scene.ego_geometry.length_m + scene.other_geometry.length_m);
  const LaneChangePlannerParameters& pp = planner.parameters();
  const double horizon = pp.max_start_delay_s + pp.max_duration_s + 2.0;
  const double y_ego = road.LaneCenterY(static_cast<int>(kEgoLane)), y_target = road.LaneCenterY(static_cast<int>(kTargetLane));
  std::vector<VehicleTrack> others;
  if (scene.lead.present)
    others.push_back(ConstantSpeedTrack(1, scene.lead.gap_m + half, y_target, v + scene.lead.relative_speed_mps, scene.other_geometry, horizon, kOtherSampleStep_s));
  if (scene.lag.present)
    others.push_back(ConstantSpeedTrack(2, -(scene.lag.gap_m + half), y_target, v + scene.lag.relative_speed_mps, scene.other_geometry, horizon, kOtherSampleStep_s));
  if (scene.leader.present)
    others.push_back(ConstantSpeedTrack(3, scene.leader.gap_m + half, y_ego, v + scene.leader.relative_speed_mps, scene.other_geometry, horizon, kOtherSampleStep_s));

  LaneChangeRequest req;
  req.ego.t_s = 0.0;
  req.ego.x_m = 0.0;
  req.ego.y_m = y_ego;
  req.ego.speed_mps = v;
  req.ego_geometry = scene.ego_geometry;
  req.source_lane = static_cast<int>(kEgoLane);
  req.target_lane = static_cast<int>(kTargetLane);
  const LaneChangePlan plan = planner.Plan(req, others);
  GapSweepCell c;
  c.accepted = plan.accepted();
  c.status = ToString(plan.status);
  if (!c.accepted) return c;
  c.start_delay_s = plan.start_delay_s;
  c.duration_s = plan.duration_s;
  c.time_to_complete_s = plan.start_delay_s + plan.duration_s;
  c.peak_lat_acc_mps2 = plan.peak_lateral_accel_mps2;
  c.min_safety_margin_m = plan.min_safety_margin_m;
  std::vector<double> times;
  for (double t = 0.0; t <= plan.end_time_s + 1e-9; t += 0.1) times.push_back(t);
  if (times.size() < 2) times.push_back(plan.end_time_s);
  const Trajectory ego = plan.reference->ToTrajectory(times);
  const RiskSummary risk = RiskAlongTrajectory(ego, scene.ego_geometry, others, times, planner.safe_distance_model(), rai);
  c.max_rai_gap = risk.max_rai_gap;
  c.max_rai_field = risk.max_rai_field;
  return c;
}

std::vector<GapSweepCell> RunGapSweep(const GapSweepOptions& options) {
  options.Validate();
  const LaneChangePlanner planner(options.planner, DefaultSafeDistanceModel(), Highway());
  std::vector<double> gaps = options.gaps_m;
  std::sort(gaps.begin(), gaps.end());
  std::vector<GapSweepCell> cells;
  for (const std::string& sweep : options.sweeps)
    for (double dv : options.relative_speeds_mps)
      for (double g : gaps) {
        GapSweepScene s = options.base;
        SweepVehicle& veh = sweep == "lead" ? s.lead : sweep == "lag" ? s.lag : s.leader;
        veh.present = true;
        veh.gap_m = g;
        veh.relative_speed_mps = dv;
        GapSweepCell c = EvaluateGapScene(s, planner, options.rai);
        c.sweep = sweep;
        c.gap_m = g;
        c.relative_speed_mps = dv;
        cells.push_back(std::move(c));
      }
  return cells;
}

}  // namespace safelane
