#pragma once
// The two MPC problems the benchmark and the tests run (docs/mpc.md):
//  - the NMPC reference problem of NMPC-BENCHMARK.md (kinematic bicycle, three constant-speed
//    obstacles as ellipses, hard constraints), posed through the ordinary NonlinearMpc API;
//  - the toolkit's default problem: dynamic bicycle with Pacejka tyres, three predicted
//    obstacles with soft Gipps constraints, steering-rate and lateral-acceleration limits, a
//    lane change from lane 2 to lane 3 of a three-lane highway.
// Both closed loops apply u_0, advance the state with the MPC's own RK4 model, and move the
// obstacles at constant speed (their predicted tracks are then their true future).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "safelane/control/mpc.hpp"

namespace safelane {

struct MpcScenario {
  std::string name;
  bool dynamic_model = false;  ///< DynamicBicycle (true) or KinematicBicycle (false)
  KinematicBicycle kinematic{1.156, 1.423};
  DynamicBicycle dynamic;
  MpcSettings settings;                 ///< of the repeated t0 solves
  MpcSettings closed_loop_settings;     ///< of the closed loops (warm and cold)
  double t0_s = 0.0;
  Eigen::VectorXd x_init;
  ControlInput u_prev;
  std::shared_ptr<const MpcReference> reference;
  std::vector<VehicleTrack> obstacles;
};

MpcScenario NmpcReferenceScenario();
MpcScenario NmpcDefaultScenario();

/// A controller for the scenario's model and `settings`.
std::unique_ptr<NonlinearMpc> MakeMpc(const MpcScenario& scenario, const MpcSettings& settings);
inline std::unique_ptr<NonlinearMpc> MakeMpc(const MpcScenario& scenario) { return MakeMpc(scenario, scenario.settings); }

struct ClosedLoopStep {
  double t_s = 0.0;
  Eigen::VectorXd x;     ///< state at t_s (before applying the input)
  ControlInput u;        ///< applied input
  SolveStats stats;
};

/// Receding horizon from the scenario's initial state: solve, apply u_0, advance the state with
/// RK4 of the scenario's model over one step, u_prev = u_0, t0 += dt.
std::vector<ClosedLoopStep> RunClosedLoop(const MpcScenario& scenario, NonlinearMpc& mpc, int steps, MpcStart start);

}  // namespace safelane

namespace safelane {

/// The wall times a benchmark counts its solves against; the benchmark itself solves without a
/// limit, so these say what a controller would have missed without changing what is solved.
struct SolveDeadlines {
  double controller_limit_s = kControllerWallClockLimit_s;  ///< a controller's limit per solve
  double period_s = 0.1;                                   ///< the control period
};

/// Figures of one benchmark run (a set of solves), as `safelane benchmark nmpc` reports them.
struct MpcRunSummary {
  int solves = 0;
  int solved = 0;
  int fallbacks = 0;
  std::string status;                  ///< "solved" when all solved, else the first failure's status
  double iterations_median = 0.0;
  double iterations_max = 0.0;
  int iterations_total = 0;            ///< over all solves: the run's work, free of the machine's timing noise
  double objective = 0.0;              ///< of the first solve (cold: the t0 = 0 solve)
  int iterations_first = 0;
  double solve_ms_median = 0.0, solve_ms_p90 = 0.0, solve_ms_p99 = 0.0, solve_ms_max = 0.0, solve_ms_min = 0.0;
  double eval_ms_median = 0.0;
  double cpu_ms_mean = 0.0;            ///< process CPU time per solve (less sensitive to a loaded machine)
  double eval_fraction = 0.0;          ///< sum of evaluation time / sum of wall time
  double max_safety_violation = 0.0;
  double max_constraint_violation = 0.0;
  std::vector<std::pair<std::string, int>> statuses;  ///< count per status
  /// Solves whose wall time exceeded SolveDeadlines::controller_limit_s / period_s. Timing
  /// figures like solve_ms: they change with the machine's speed, the others above do not.
  int over_controller_limit = 0;
  int over_period = 0;
};
MpcRunSummary SummariseSolves(const std::vector<SolveStats>& stats, const SolveDeadlines& deadlines = {});

struct MpcBenchmarkCases {
  MpcRunSummary cold;              ///< repeated cold solves at t0
  MpcRunSummary closed_loop_warm;
  MpcRunSummary closed_loop_cold;
  Eigen::VectorXd final_state_warm;
  SolveDeadlines deadlines;        ///< what the over_* counts were counted against
  double wall_clock_limit_s = kNoWallClockLimit_s;  ///< the limit every solve ran with
  /// Whether iterations, statuses and objectives could depend on the machine's speed (a limit
  /// was imposed, or Ipopt's max_cpu_time was among the options): IpoptSettings::DependsOnWallClock.
  bool depends_on_wall_clock = false;
};
/// Runs the three cases of the NMPC benchmark on one scenario: the t0 solves with `settings`,
/// the closed loops with `closed_loop_settings` (one controller each).
///
/// Every solve runs with the wall-clock limit `wall_clock_limit_s` in place of the scenario's
/// own (the default problem's controller settings carry 80 ms): by default none, so that the
/// iterations, objectives, statuses and solved counts are a function of the problem alone and
/// the same on a slow and a fast machine. The scenario's own limit (kControllerWallClockLimit_s
/// where it has none) and its control period become the deadlines the solves are counted against.
MpcBenchmarkCases RunMpcBenchmark(const MpcScenario& scenario, int closed_loop_steps, int cold_repeats,
                                  double wall_clock_limit_s = kNoWallClockLimit_s);
/// The line the benchmarks print about the BLAS under MUMPS (LoadedBlasLibrary), with a warning
/// when it is OpenBLAS: the solves then take 1.15-1.5x longer (docs/mpc.md, "Measured").
std::string MumpsBlasLine();

}  // namespace safelane
