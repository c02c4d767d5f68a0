// mpc_solve: one nonlinear MPC solve with predicted obstacles. The ego (dynamic bicycle, BMW 320i,
// Pacejka tyres) drives at 25 m/s in lane 2 behind a slower lorry and plans a lane change to
// lane 3 between a leader and a faster lag car; the obstacles' predictions come from a
// constant-velocity extrapolation of their present state (any Predictor's output, a
// VehicleTrack per obstacle, plugs in the same way). Prints the solve's status and statistics,
// the first input to apply, and the planned path every 0.5 s with the Gipps gaps it keeps.
// Then the same problem as a 10 Hz controller in real-time mode (MpcRealTimeOptions): every
// solve stops at a 50 ms deadline, and what each step returned is its status and fallback.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>

#include "control/nmpc_problems.hpp"

using namespace safelane;

int main() {
  MpcScenario sc = NmpcDefaultScenario();
  // A cold first solve may need more than the closed loop's 80 ms budget on a busy machine;
  // the smoke test must not depend on the machine's speed.
  sc.settings.ipopt.max_wall_time_s = 10.0;
  NonlinearMpc mpc(sc.dynamic, sc.settings);
  const MpcSolution sol = mpc.Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles);
  const SolveStats& st = sol.stats;
  std::printf("MPC solve: %s (Ipopt %s), %d iterations, cost %.4f\n", ToString(st.status), st.ipopt_status_name.c_str(),
              st.iterations, st.cost);
  std::printf("  max constraint violation %.2e, max safety violation %.2e, fallback %s\n", st.max_constraint_violation,
              st.max_safety_violation, ToString(st.fallback));
  std::printf("  wall %.2f ms = evaluation %.2f ms + solver %.2f ms\n", 1e3 * st.wall_time_s, 1e3 * st.eval_time_s,
              1e3 * st.solver_time_s);
  std::printf("  apply: steering %.4f rad, acceleration %.3f m/s^2\n", sol.first_input.steering_rad,
              sol.first_input.accel_mps2);
  std::printf("  t [s]    X [m]    Y [m]  v_x [m/s]  gap to each obstacle [m]\n");
  for (int k = 0; k <= sc.settings.horizon_steps; k += 5) {
    const double t = sol.times_s(k);
    std::printf("  %4.1f  %7.2f  %7.3f  %8.3f  ", t, sol.states(k, 0), sol.states(k, 1), sol.states(k, 3));
    for (const VehicleTrack& o : sc.obstacles) {
      const TrajectoryPoint p = o.trajectory.Sample(t);
      std::printf(" %7.2f", p.x_m - sol.states(k, 0));
    }
    std::printf("\n");
  }

  // Real-time mode: a solve still running at the deadline returns the best iterate that satisfies
  // the dynamics and the hard constraints (fallback "deadline_iterate"), else the previous plan
  // shifted by one stage, else braking in lane. Off by default, since what a solve returns then
  // depends on the machine's speed; on a fast machine no step reaches the deadline.
  MpcSettings real_time = sc.closed_loop_settings;
  real_time.ipopt.max_wall_time_s = kNoWallClockLimit_s;
  real_time.ipopt.real_time.enabled = true;
  real_time.ipopt.real_time.deadline_s = 0.05;
  constexpr int kSteps = 30;
  const auto controller = MakeMpc(sc, real_time);
  std::map<std::string, int> outcomes;
  double slowest_ms = 0.0;
  bool every_step_planned = true;
  for (const ClosedLoopStep& step : RunClosedLoop(sc, *controller, kSteps, MpcStart::kWarm)) {
    ++outcomes[std::string(ToString(step.stats.status)) + " / " + ToString(step.stats.fallback)];
    slowest_ms = std::max(slowest_ms, 1e3 * step.stats.wall_time_s);
    every_step_planned = every_step_planned && (IsSolved(step.stats.status) || step.stats.fallback != MpcFallback::kNone);
  }
  std::printf("real-time closed loop, %d steps, deadline %.0f ms: slowest solve %.1f ms\n", kSteps,
              1e3 * real_time.ipopt.real_time.deadline_s, slowest_ms);
  for (const auto& [outcome, count] : outcomes) std::printf("  %3d x %s (status / fallback)\n", count, outcome.c_str());
  return (IsSolved(st.status) || st.fallback != MpcFallback::kNone) && every_step_planned ? 0 : 1;
}
