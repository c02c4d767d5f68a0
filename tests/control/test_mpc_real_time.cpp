// Real-time mode of the MPC (MpcRealTimeOptions, docs/mpc.md "Real-time mode"): a solve stopped
// at its deadline returns the best iterate that satisfies the dynamics and the hard constraints,
// else the previous plan shifted by one stage, else the braking fallback, each with its status;
// and with the mode off (the default) nothing a solve returns changes.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "control/nmpc_problems.hpp"
#include "safelane/dynamics/rk4.hpp"

using namespace safelane;

namespace {

// Every solve is late: the deadline has passed when Ipopt reports its iteration 0.
constexpr double kAlwaysLate_s = 1e-9;
// Far beyond any solve of these problems: the deadline never stops one.
constexpr double kNeverLate_s = 10.0;
// A usable iterate's largest constraint violation (MpcRealTimeOptions::max_violation's default).
constexpr double kUsableViolation = 1e-4;
// Re-integrating the plan's inputs may drift from its states by the per-stage violation times
// the stages (40), plus rounding.
constexpr double kRolloutTolerance = 40 * kUsableViolation + 1e-9;

MpcSettings RealTime(MpcSettings s, double deadline_s) {
  s.ipopt.max_wall_time_s = kNoWallClockLimit_s;
  s.ipopt.real_time.enabled = true;
  s.ipopt.real_time.deadline_s = deadline_s;
  return s;
}

/// Largest difference between the plan's states and the states its inputs give from its x_0
/// with the MPC's own model and RK4 step, and whether its inputs keep their bounds.
double RolloutDeviation(const MpcScenario& sc, const MpcSettings& s, const MpcSolution& sol) {
  double worst = 0.0;
  DynamicBicycle::State<double> x = sol.states.row(0).transpose();
  for (int k = 0; k < s.horizon_steps; ++k) {
    DynamicBicycle::Input<double> u;
    u << sol.inputs(k, 0), sol.inputs(k, 1);
    x = Rk4Step<DynamicBicycle, double>(sc.dynamic, x, u, s.step_s, s.rk4_substeps);
    for (int i = 0; i < DynamicBicycle::kStates; ++i) worst = std::max(worst, std::abs(x(i) - sol.states(k + 1, i)));
  }
  return worst;
}

bool InputsWithinBounds(const MpcSettings& s, const MpcSolution& sol) {
  constexpr double kBoundRelax = 1e-6;  // Ipopt relaxes the bounds by 1e-8 relative
  for (int k = 0; k < sol.inputs.rows(); ++k)
    if (std::abs(sol.inputs(k, 0)) > s.max_steering_rad + kBoundRelax || sol.inputs(k, 1) < s.min_accel_mps2 - kBoundRelax ||
        sol.inputs(k, 1) > s.max_accel_mps2 + kBoundRelax)
      return false;
  return true;
}

}  // namespace

TEST_CASE("real-time mode: a solve stopped at its deadline returns an iterate that satisfies the dynamics", "[integration][control]") {
  const MpcScenario sc = NmpcDefaultScenario();
  // From the always-late deadline (Ipopt's iteration 0, the cold roll-out) to a few iterations
  // of the 20-odd this solve needs: whichever iterate the deadline catches, a returned
  // "deadline_iterate" plan must start at x_init and follow the model within the tolerance.
  for (const double deadline_s : {kAlwaysLate_s, 2e-3, 5e-3, 1e-2}) {
    const MpcSettings s = RealTime(sc.settings, deadline_s);
    NonlinearMpc mpc(sc.dynamic, s);
    const MpcSolution sol = mpc.Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
    const SolveStats& st = sol.stats;
    INFO("deadline " << deadline_s << " s: " << ToString(st.status) << ", " << ToString(st.fallback) << ": " << st.message);
    if (IsSolved(st.status)) continue;  // a fast machine may converge inside the longer deadlines
    CHECK(st.status == MpcStatus::kTimeLimit);
    if (deadline_s == kAlwaysLate_s) {
      // The cold start (zero inputs, states rolled out from x_init) satisfies the dynamics: it is
      // the iterate returned, not the braking fallback.
      CHECK(st.iterations == 0);
      REQUIRE(st.fallback == MpcFallback::kDeadlineIterate);
      CHECK(sol.inputs.cwiseAbs().maxCoeff() < 1e-2);  // Ipopt's push off the bounds aside: zero inputs
    }
    if (st.fallback != MpcFallback::kDeadlineIterate) continue;
    CHECK(st.max_constraint_violation <= kUsableViolation);
    CHECK(RolloutDeviation(sc, s, sol) <= kRolloutTolerance);
    CHECK(InputsWithinBounds(s, sol));
    for (int i = 0; i < sc.x_init.size(); ++i) CHECK(sol.states(0, i) == Approx(sc.x_init(i)).margin(kUsableViolation));
    CHECK(st.message.find("deadline") != std::string::npos);
  }
}

TEST_CASE("real-time mode: without a usable iterate at the deadline, the previous plan shifted, then braking", "[integration][control]") {
  const MpcScenario sc = NmpcDefaultScenario();
  const MpcSettings s = RealTime(sc.settings, kAlwaysLate_s);
  NonlinearMpc mpc(sc.dynamic, s);
  const MpcSolution first = mpc.Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(first.stats.fallback == MpcFallback::kDeadlineIterate);
  // The plant moved off the plan (0.3 m sideways, 1 m/s faster): the shifted warm start starts at
  // the measured state, so its first stage breaks the dynamics, and iteration 0, where the
  // deadline stops the solve, is no usable plan.
  Eigen::VectorXd x1 = first.states.row(1).transpose();
  x1(1) += 0.3;
  x1(3) += 1.0;
  const ControlInput u0{first.inputs(0, 0), first.inputs(0, 1)};
  const MpcSolution shifted = mpc.Solve(sc.t0_s + s.step_s, x1, u0, *sc.reference, sc.obstacles, MpcStart::kWarm);
  INFO(shifted.stats.message);
  CHECK(shifted.stats.status == MpcStatus::kTimeLimit);
  REQUIRE(shifted.stats.fallback == MpcFallback::kShiftedPlan);
  CHECK(shifted.first_input.steering_rad == first.inputs(1, 0));
  CHECK(shifted.first_input.accel_mps2 == first.inputs(1, 1));
  // Still late, still off the plan: at most max_shifted_plan_fallbacks shifted plans in a row,
  // then braking in lane.
  MpcSolution next = shifted;
  int shifts = 1;
  for (int step = 2; step <= s.max_shifted_plan_fallbacks + 1; ++step) {
    x1(1) += 0.3;
    next = mpc.Solve(sc.t0_s + step * s.step_s, x1, u0, *sc.reference, sc.obstacles, MpcStart::kWarm);
    INFO("step " << step << ": " << next.stats.message);
    CHECK(next.stats.status == MpcStatus::kTimeLimit);
    if (next.stats.fallback == MpcFallback::kShiftedPlan) ++shifts;
  }
  CHECK(shifts == s.max_shifted_plan_fallbacks);
  CHECK(next.stats.fallback == MpcFallback::kBrakeInLane);
  CHECK(next.first_input.accel_mps2 == -s.fallback_decel_mps2);
}

TEST_CASE("real-time mode: off changes nothing, and a deadline that never comes changes nothing either", "[integration][control]") {
  constexpr int kSteps = 30;
  const MpcScenario sc = NmpcReferenceScenario();
  const auto run = [&](const MpcSettings& s) {
    auto mpc = MakeMpc(sc, s);
    return RunClosedLoop(sc, *mpc, kSteps, MpcStart::kWarm);
  };
  const std::vector<ClosedLoopStep> base = run(sc.closed_loop_settings);
  MpcSettings off = sc.closed_loop_settings;  // off, with every other real-time figure changed
  off.ipopt.real_time.deadline_s = kAlwaysLate_s;
  off.ipopt.real_time.max_violation = 1.0;
  CHECK_FALSE(off.ipopt.DependsOnWallClock());
  const std::vector<ClosedLoopStep> same = run(off);
  // On, with a deadline no solve reaches: the iterates it keeps must not perturb the solves.
  const MpcSettings never_late = RealTime(sc.closed_loop_settings, kNeverLate_s);
  CHECK(never_late.ipopt.DependsOnWallClock());
  const std::vector<ClosedLoopStep> on = run(never_late);
  REQUIRE(base.size() == static_cast<std::size_t>(kSteps));
  REQUIRE(same.size() == base.size());
  REQUIRE(on.size() == base.size());
  for (std::size_t k = 0; k < base.size(); ++k) {
    INFO("step " << k);
    CHECK(same[k].x == base[k].x);
    CHECK(same[k].stats.iterations == base[k].stats.iterations);
    CHECK(same[k].stats.cost == base[k].stats.cost);
    CHECK(on[k].x == base[k].x);
    CHECK(on[k].stats.iterations == base[k].stats.iterations);
    CHECK(on[k].stats.cost == base[k].stats.cost);
    CHECK(on[k].stats.fallback == MpcFallback::kNone);
  }
}

TEST_CASE("MpcRealTimeOptions: validated, and real-time results depend on the wall clock", "[unit][control]") {
  IpoptSettings s;
  CHECK_FALSE(s.real_time.enabled);  // the comparison's results must not depend on the machine
  CHECK_FALSE(s.DependsOnWallClock());
  s.real_time.enabled = true;
  CHECK(s.DependsOnWallClock());
  s.real_time.deadline_s = 0.0;
  CHECK_THROWS(s.Validate());
  s.real_time.deadline_s = 0.05;
  s.real_time.max_violation = 0.0;
  CHECK_THROWS(s.Validate());
}
