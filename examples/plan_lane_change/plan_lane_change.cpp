// Shows: the NLopt lane-change tuner planning a left change (lane 2 -> 3, y_f = +3.75 m) among
// three predicted vehicles: a slower leader in the ego's lane, and a lead and a lag vehicle in
// the target lane, the lag one still too close, so the change has to wait for the gap to open.
// The predictions here are constant-velocity tracks; any Predictor's VehicleTrack output works.
// Plans with the gradient-based (LD_SLSQP, exact AutoDiff gradients) and the derivative-free
// (LN_COBYLA) algorithm, times each over repeated solves, and evaluates the plan's Gipps
// distances and RAI over the predicted horizon.
// Prints: each algorithm's status, delay, duration, length, cost, evaluations and solve time
// (mean, min-max over the repeats), then the plan's safety summary.
// Writes: plan_lane_change.csv (the reference path sampled at 10 Hz with the centre distance and Gipps safe
// distance to each vehicle, RAI_gap and RAI_field) and plan_lane_change.json (plan, settings,
// timing, provenance) in the directory given as the first argument (default: the current one).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "safelane/core/io.hpp"
#include "safelane/core/provenance.hpp"
#include "safelane/planning/lane_change_planner.hpp"
#include "safelane/safety/risk.hpp"

namespace {

using namespace safelane;

// A constant-velocity prediction at 10 Hz over 10 s, as the "cv" predictor would give.
VehicleTrack ConstantVelocity(int id, double x, double y, double v, const VehicleGeometry& g) {
  std::vector<TrajectoryPoint> pts;
  for (int k = 0; k <= 100; ++k) {
    const double t = 0.1 * k;
    pts.push_back({t, x + v * t, y, 0.0, v, 0.0});
  }
  return {id, g, Trajectory(pts)};
}

struct Timing {
  double mean_ms = 0, min_ms = 1e30, max_ms = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string out_dir = argc > 1 ? argv[1] : ".";
  const Highway highway;
  const VehicleGeometry car;  // BMW 320i footprint
  const double lane3 = highway.LaneCenterY(3), lane2 = highway.LaneCenterY(2);
  const std::vector<VehicleTrack> predicted{
      ConstantVelocity(1, 60.0, lane2, 22.0, car),   // current-lane leader, slower
      ConstantVelocity(2, 35.0, lane3, 26.0, car),   // target-lane lead
      ConstantVelocity(3, -5.0, lane3, 22.0, car),   // target-lane lag, almost beside the ego
  };
  LaneChangeRequest req;
  req.ego = {0.0, 0.0, lane2, 0.0, 25.0, 0.0};
  req.ego_geometry = car;
  req.source_lane = 2;
  req.target_lane = 3;

  constexpr int kRepeats = 50;
  std::printf("ego 25 m/s in lane 2; leader +60 m @22, target lead +35 m @26, target lag -5 m @22 m/s\n");
  std::printf("%-10s %-12s %9s %9s %9s %9s %6s %22s\n", "algorithm", "status", "delay[s]", "T[s]", "x_f[m]", "cost",
              "evals", "solve [ms] mean (min-max)");
  LaneChangePlan plan;
  nlohmann::json runs = nlohmann::json::array();
  LaneChangePlannerParameters params;
  for (LaneChangeAlgorithm alg : {LaneChangeAlgorithm::kGradientSlsqp, LaneChangeAlgorithm::kDerivativeFreeCobyla}) {
    params.algorithm = alg;
    const LaneChangePlanner planner(params, DefaultSafeDistanceModel(), highway);
    Timing tm;
    LaneChangePlan p;
    for (int r = 0; r < kRepeats; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      p = planner.Plan(req, predicted);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      tm.mean_ms += ms / kRepeats;
      tm.min_ms = std::min(tm.min_ms, ms);
      tm.max_ms = std::max(tm.max_ms, ms);
    }
    std::printf("%-10s %-12s %9.4f %9.4f %9.3f %9.4f %6d %10.3f (%.3f-%.3f)\n", ToString(alg), ToString(p.status),
                p.start_delay_s, p.duration_s, p.length_m, p.cost, p.evaluations, tm.mean_ms, tm.min_ms, tm.max_ms);
    runs.push_back({{"algorithm", ToString(alg)}, {"status", ToString(p.status)}, {"message", p.message},
                    {"start_delay_s", p.start_delay_s}, {"duration_s", p.duration_s}, {"length_m", p.length_m},
                    {"cost", p.cost}, {"evaluations", p.evaluations},
                    {"solve_ms", {{"mean", tm.mean_ms}, {"min", tm.min_ms}, {"max", tm.max_ms}, {"repeats", kRepeats}}}});
    if (alg == LaneChangeAlgorithm::kGradientSlsqp) plan = p;
  }
  if (!plan.accepted()) {
    std::printf("no plan: %s\n", plan.message.c_str());
    return 1;
  }

  // The plan against the predictions: gaps, Gipps distances and RAI at 10 Hz over the manoeuvre.
  const GippsSafeDistanceModel gipps;
  std::vector<double> times;
  for (double t = 0.0; t <= plan.end_time_s + 1.0 + 1e-9; t += 0.1) times.push_back(t);
  const Trajectory ego_plan = plan.reference->ToTrajectory(times);
  const RiskSummary risk = PredictedRisk(ego_plan, car, predicted, times, gipps);
  const std::string csv = out_dir + "/plan_lane_change.csv";
  WriteFileAtomically(csv, [&](std::ostream& os) {
    os << std::setprecision(10) << "t_s,x_m,y_m,heading_rad,speed_mps,curvature_1pm,lateral_accel_mps2,lateral_jerk_mps3";
    for (const auto& o : predicted) os << ",centre_distance_" << o.id << "_m,safe_distance_" << o.id << "_m";
    os << ",rai_gap,rai_field\n";
    for (std::size_t k = 0; k < times.size(); ++k) {
      const ReferencePoint r = plan.reference->Sample(times[k]);
      os << r.t_s << ',' << r.x_m << ',' << r.y_m << ',' << r.heading_rad << ',' << r.speed_mps << ','
         << r.curvature_1pm << ',' << r.lateral_accel_mps2 << ',' << r.lateral_jerk_mps3;
      for (const auto& o : predicted) {
        // Centre-to-centre distance along x, and the Gipps distance for the pair in its actual order.
        const TrajectoryPoint p = o.trajectory.Sample(times[k]);
        const double dx = p.x_m - r.x_m;
        const double safe = dx >= 0 ? gipps.Distance(r.longitudinal_speed_mps, p.speed_mps, car.length_m, o.geometry.length_m)
                                    : gipps.Distance(p.speed_mps, r.longitudinal_speed_mps, o.geometry.length_m, car.length_m);
        os << ',' << std::abs(dx) << ',' << safe;
      }
      os << ',' << risk.samples[k].rai_gap << ',' << risk.samples[k].rai_field << '\n';
    }
  });
  nlohmann::json provenance = nlohmann::json::object();  // the block every result file carries
  auto record = [&](const char* key, const std::string& value) { provenance[key] = value; };
  const Provenance provenance_now = CurrentProvenance("");
  Provenance::VisitFields(record, provenance_now);
  const nlohmann::json summary = {
      {"example", "plan_lane_change"},
      {"scene", {{"ego_speed_mps", 25.0}, {"leader", "+60 m, 22 m/s, lane 2"}, {"target_lead", "+35 m, 26 m/s, lane 3"},
                 {"target_lag", "-5 m, 22 m/s, lane 3"}, {"prediction", "constant velocity"}}},
      {"settings", {{"max_lateral_accel_mps2", params.max_lateral_accel_mps2}, {"min_duration_s", params.min_duration_s},
                    {"max_duration_s", params.max_duration_s}, {"max_start_delay_s", params.max_start_delay_s},
                    {"safety_buffer_m", params.safety_buffer_m}, {"constraint_samples", params.constraint_samples},
                    {"weights", {{"lateral_accel", params.weights.lateral_accel_s3pm2},
                                 {"lateral_jerk", params.weights.lateral_jerk_s5pm2},
                                 {"time", params.weights.time_1ps}, {"distance", params.weights.distance_1pm}}},
                    {"safe_distance_model", gipps.name()}}},
      {"runs", runs},
      {"plan", {{"min_safety_margin_m", plan.min_safety_margin_m}, {"critical_obstacle_id", plan.critical_obstacle_id},
                {"peak_lateral_accel_mps2", plan.peak_lateral_accel_mps2}, {"max_rai_gap", risk.max_rai_gap},
                {"max_rai_field", risk.max_rai_field}}},
      {"provenance", provenance}};
  WriteFileAtomically(out_dir + "/plan_lane_change.json", [&](std::ostream& os) { os << summary.dump(2) << '\n'; });
  std::printf("plan: wait %.2f s, change over %.2f s / %.1f m; smallest margin to the Gipps distance %.2f m (vehicle %d)\n",
              plan.start_delay_s, plan.duration_s, plan.length_m, plan.min_safety_margin_m, plan.critical_obstacle_id);
  std::printf("      peak lateral acceleration %.3f m/s^2; predicted RAI_gap max %.3f, RAI_field max %.3f\n",
              plan.peak_lateral_accel_mps2, risk.max_rai_gap, risk.max_rai_field);
  std::printf("wrote %s and %s/plan_lane_change.json\n", csv.c_str(), out_dir.c_str());
  return 0;
}
