#include "control/nmpc_problems.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <map>

#include "safelane/core/highway.hpp"
#include "safelane/core/statistics.hpp"
#include "safelane/core/version.hpp"
#include "safelane/dynamics/rk4.hpp"

namespace safelane {

MpcScenario NmpcReferenceScenario() {
  MpcScenario s;
  s.name = "reference";
  s.dynamic_model = false;
  s.kinematic = KinematicBicycle(1.156, 1.423);
  s.settings = MpcSettings::ReferenceProblem();
  s.closed_loop_settings = MpcSettings::ReferenceClosedLoop();
  s.x_init = Eigen::Vector4d(0.0, 0.0, 0.0, 25.0);
  s.reference = std::make_shared<ConstantLaneReference>(3.75, 25.0);
  s.obstacles = {ConstantSpeedTrack(1, 30.0, 3.75, 22.0), ConstantSpeedTrack(2, -25.0, 3.75, 27.0),
                 ConstantSpeedTrack(3, 45.0, 0.0, 23.0)};
  return s;
}

MpcScenario NmpcDefaultScenario() {
  MpcScenario s;
  s.name = "default";
  s.dynamic_model = true;
  const Highway road;  // three 3.75 m lanes, lane 2 centred on y = 0
  s.dynamic = DynamicBicycle(VehicleParameters::Bmw320i(), MpcDynamicBicycleOptions());
  s.settings = MpcSettings::DynamicDefault(road.RightEdgeY(), road.LeftEdgeY());
  s.closed_loop_settings = s.settings;
  Eigen::VectorXd x(6);
  x << 0.0, 0.0, 0.0, 25.0, 0.0, 0.0;
  s.x_init = x;
  // Lane change from lane 2 (y = 0) to lane 3 (y = 3.75) along the cubic path over 100 m.
  s.reference = std::make_shared<CubicLaneChangeReference>(0.0, 0.0, road.LaneCenterY(3), 100.0, 25.0);
  const VehicleGeometry car;  // BMW 320i footprint
  const VehicleGeometry truck{12.0, 2.55};
  s.obstacles = {ConstantSpeedTrack(1, 45.0, road.LaneCenterY(2), 21.0, truck),   // slower lorry ahead in lane 2
                 ConstantSpeedTrack(2, 60.0, road.LaneCenterY(3), 26.0, car),     // leader in the target lane
                 ConstantSpeedTrack(3, -40.0, road.LaneCenterY(3), 27.0, car)};   // lag car in the target lane
  return s;
}

std::unique_ptr<NonlinearMpc> MakeMpc(const MpcScenario& scenario, const MpcSettings& settings) {
  if (scenario.dynamic_model) return std::make_unique<NonlinearMpc>(scenario.dynamic, settings);
  return std::make_unique<NonlinearMpc>(scenario.kinematic, settings);
}

namespace {
template <typename Model>
Eigen::VectorXd Advance(const Model& model, const Eigen::VectorXd& x, const ControlInput& u, const MpcSettings& s) {
  const typename Model::template State<double> xs = x;
  const typename Model::template Input<double> us(u.steering_rad, u.accel_mps2);
  return Rk4Step<Model, double>(model, xs, us, s.step_s, s.rk4_substeps);
}
}  // namespace

std::vector<ClosedLoopStep> RunClosedLoop(const MpcScenario& sc, NonlinearMpc& mpc, int steps, MpcStart start) {
  std::vector<ClosedLoopStep> out;
  out.reserve(steps);
  Eigen::VectorXd x = sc.x_init;
  ControlInput u_prev = sc.u_prev;
  double t = sc.t0_s;
  mpc.Reset();
  for (int i = 0; i < steps; ++i) {
    const MpcSolution sol = mpc.Solve(t, x, u_prev, *sc.reference, sc.obstacles, start);
    out.push_back({t, x, sol.first_input, sol.stats});
    x = sc.dynamic_model ? Advance(sc.dynamic, x, sol.first_input, sc.settings)
                         : Advance(sc.kinematic, x, sol.first_input, sc.settings);
    u_prev = sol.first_input;
    t += sc.settings.step_s;
  }
  return out;
}

}  // namespace safelane

namespace safelane {

MpcRunSummary SummariseSolves(const std::vector<SolveStats>& stats, const SolveDeadlines& deadlines) {
  MpcRunSummary r;
  r.solves = static_cast<int>(stats.size());
  r.status = "solved";
  std::vector<double> ms, eval_ms, iters;
  double eval = 0.0, wall = 0.0;
  std::map<std::string, int> counts;
  for (const SolveStats& s : stats) {
    ms.push_back(1e3 * s.wall_time_s);
    eval_ms.push_back(1e3 * s.eval_time_s);
    iters.push_back(s.iterations);
    r.iterations_total += s.iterations;
    eval += s.eval_time_s;
    wall += s.wall_time_s;
    if (IsSolved(s.status))
      ++r.solved;
    else if (r.status == "solved")
      r.status = ToString(s.status);
    if (s.fallback != MpcFallback::kNone) ++r.fallbacks;
    ++counts[ToString(s.status)];
    r.max_safety_violation = std::max(r.max_safety_violation, s.max_safety_violation);
    r.max_constraint_violation = std::max(r.max_constraint_violation, s.max_constraint_violation);
    if (s.wall_time_s > deadlines.controller_limit_s) ++r.over_controller_limit;
    if (s.wall_time_s > deadlines.period_s) ++r.over_period;
  }
  if (!stats.empty()) {
    r.objective = stats.front().cost;
    r.iterations_first = stats.front().iterations;
  }
  // Solve times and iterations are finite; a run without solves reports 0 (the table's convention).
  const auto Percentile = [](const std::vector<double>& v, double q) { return Quantile(v, q, NonFinite::kKeep, 0.0); };
  r.iterations_median = Percentile(iters, 0.5);
  r.iterations_max = Percentile(iters, 1.0);
  r.solve_ms_median = Percentile(ms, 0.5);
  r.solve_ms_p90 = Percentile(ms, 0.9);
  r.solve_ms_p99 = Percentile(ms, 0.99);
  r.solve_ms_max = Percentile(ms, 1.0);
  r.solve_ms_min = Percentile(ms, 0.0);
  r.eval_ms_median = Percentile(eval_ms, 0.5);
  r.eval_fraction = wall > 0.0 ? eval / wall : 0.0;
  r.statuses.assign(counts.begin(), counts.end());
  return r;
}

std::string MumpsBlasLine() {
  const std::string blas = LoadedBlasLibrary();
  std::string line = "BLAS under MUMPS: " + blas;
  if (blas.find("openblas") != std::string::npos)
    line += "\n  (OpenBLAS: slower than the reference BLAS on MUMPS' small fronts; docs/mpc.md, \"Measured\")";
  return line;
}

namespace {
// The deadlines a scenario's solves are counted against: its controller's own limit (the
// toolkit's controller limit where the scenario sets none) and its control period.
SolveDeadlines ScenarioDeadlines(const MpcScenario& sc) {
  SolveDeadlines d;
  const double own = sc.closed_loop_settings.ipopt.max_wall_time_s;
  d.controller_limit_s = own < kNoWallClockLimit_s ? own : kControllerWallClockLimit_s;
  d.period_s = sc.closed_loop_settings.step_s;
  return d;
}
}  // namespace

MpcBenchmarkCases RunMpcBenchmark(const MpcScenario& scenario, int closed_loop_steps, int cold_repeats,
                                  double wall_clock_limit_s) {
  MpcBenchmarkCases out;
  out.deadlines = ScenarioDeadlines(scenario);
  out.wall_clock_limit_s = wall_clock_limit_s;
  MpcScenario sc = scenario;
  for (MpcSettings* s : {&sc.settings, &sc.closed_loop_settings}) {
    s->ipopt.max_wall_time_s = wall_clock_limit_s;
    out.depends_on_wall_clock = out.depends_on_wall_clock || s->ipopt.DependsOnWallClock();
  }
  std::unique_ptr<NonlinearMpc> mpc = MakeMpc(sc);
  std::vector<SolveStats> stats;
  std::clock_t c0 = std::clock();
  for (int i = 0; i < cold_repeats; ++i)
    stats.push_back(mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold).stats);
  out.cold = SummariseSolves(stats, out.deadlines);
  out.cold.cpu_ms_mean = 1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC / std::max(1, cold_repeats);
  mpc.reset();  // one Ipopt application at a time
  mpc = MakeMpc(sc, sc.closed_loop_settings);
  for (const MpcStart start : {MpcStart::kWarm, MpcStart::kCold}) {
    c0 = std::clock();
    const std::vector<ClosedLoopStep> loop = RunClosedLoop(sc, *mpc, closed_loop_steps, start);
    const double cpu_ms = 1e3 * double(std::clock() - c0) / CLOCKS_PER_SEC / std::max(1, closed_loop_steps);
    stats.clear();
    for (const ClosedLoopStep& s : loop) stats.push_back(s.stats);
    MpcRunSummary& r = start == MpcStart::kWarm ? out.closed_loop_warm : out.closed_loop_cold;
    r = SummariseSolves(stats, out.deadlines);
    r.cpu_ms_mean = cpu_ms;
    if (start == MpcStart::kWarm) out.final_state_warm = loop.back().x;
  }
  return out;
}

}  // namespace safelane
