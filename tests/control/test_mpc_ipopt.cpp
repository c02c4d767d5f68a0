// The MPC with Ipopt: the reference problem's iterations and objective, Ipopt's own
// derivative checker (and that it catches a wrong Hessian), constraint satisfaction of
// solutions, soft constraints in an infeasible case, the fallback on a forced failure,
// warm versus cold closed loops, a change of obstacle set, obstacles left out because they
// cannot bind, and the thread guard.
#include <IpIpoptApplication.hpp>
#include <dlfcn.h>
#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "control/ipopt_lock.hpp"
#include "control/mpc_tnlp.hpp"
#include "control/nmpc_problems.hpp"
#include "safelane/core/error.hpp"
#include "safelane/core/version.hpp"

using namespace safelane;

namespace {

// NMPC-BENCHMARK.md: "J = 40.762838 (to 1e-5)".
constexpr double kReferenceObjective = 40.762838;
constexpr double kReferenceObjectiveTolerance = 1e-5;
constexpr int kReferenceIterations = 8;
// Ipopt's tol is 1e-6 on the scaled NLP error; the unscaled constraint violation of a
// converged solution is at that level too (constr_viol_tol = 1e-4 is Ipopt's own bound).
constexpr double kConstraintTolerance = 1e-6;
// No test may depend on the machine's speed: the default problem's 80 ms wall-clock limit
// (meant for a 10 Hz controller) is lifted in tests.
constexpr double kNoWallLimit_s = 1e6;

MpcScenario DefaultScenarioUntimed() {
  MpcScenario sc = NmpcDefaultScenario();
  sc.settings.ipopt.max_wall_time_s = kNoWallLimit_s;
  return sc;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Runs Ipopt's derivative checker (second order) on the MPC NLP; returns Ipopt's output.
template <typename Model>
std::string RunIpoptDerivativeChecker(const Model& model, const MpcSettings& s, const MpcScenario& sc,
                                      double hessian_scale, const std::string& out_file) {
  using namespace control_internal;
  std::lock_guard<std::recursive_mutex> lock(IpoptProcessMutex());  // held for the application's life
  auto problem = std::make_shared<MpcProblem<Model>>(model, s, static_cast<int>(sc.obstacles.size()));
  typename MpcProblem<Model>::State x0 = sc.x_init;
  problem->SetData(0.0, x0, ControlInput{}, *sc.reference, sc.obstacles);
  Ipopt::SmartPtr<MpcTnlp<Model>> tnlp = new MpcTnlp<Model>(problem);
  problem->ColdStart(tnlp->x0.data());
  tnlp->x0[MpcProblem<Model>::InputIndex(1, 0)] = 0.02;  // away from zero inputs
  tnlp->debug_hessian_scale = hessian_scale;
  {
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication();
    app->Options()->SetStringValue("sb", "yes");
    app->Options()->SetIntegerValue("print_level", 0);
    app->Options()->SetStringValue("output_file", out_file);
    app->Options()->SetIntegerValue("file_print_level", 4);
    app->Options()->SetStringValue("derivative_test", "second-order");
    app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
    app->Options()->SetNumericValue("derivative_test_tol", 1e-4);
    // Check near the starting point: Ipopt's default radius of 10 puts slacks and angles where
    // the objective is ~1e6 and forward differences lose 1e-3 to rounding.
    app->Options()->SetNumericValue("point_perturbation_radius", 0.01);
    app->Options()->SetIntegerValue("max_iter", 0);
    REQUIRE(app->Initialize("") == Ipopt::Solve_Succeeded);
    app->OptimizeTNLP(tnlp);
  }
  return ReadFile(out_file);
}

}  // namespace

TEST_CASE("reference problem: Ipopt's 8 iterations and J = 40.762838 from the cold start", "[integration][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  auto mpc = MakeMpc(sc);
  const MpcSolution sol = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  CHECK(sol.stats.status == MpcStatus::kSolved);
  CHECK(sol.stats.iterations == kReferenceIterations);
  CHECK(sol.stats.cost == Approx(kReferenceObjective).margin(kReferenceObjectiveTolerance));
  CHECK(sol.stats.fallback == MpcFallback::kNone);
  // "the car is in lane 3 within about 1 s, ends 18.6 m behind A and 16.4 m ahead of B"
  CHECK(sol.states(10, 1) == Approx(3.75).margin(0.5));
  const double tN = 4.0;
  CHECK(30.0 + 22.0 * tN - sol.states(40, 0) == Approx(18.6).margin(0.05));
  CHECK(sol.states(40, 0) - (-25.0 + 27.0 * tN) == Approx(16.4).margin(0.05));
  // The solution satisfies every constraint and bound.
  CHECK(sol.stats.max_constraint_violation < kConstraintTolerance);
  CHECK(sol.stats.max_safety_violation < kConstraintTolerance);
  for (int k = 0; k < 40; ++k) {
    CHECK(std::abs(sol.inputs(k, 0)) <= 0.5 + kConstraintTolerance);
    CHECK(sol.inputs(k, 1) >= -6.0 - kConstraintTolerance);
    CHECK(sol.inputs(k, 1) <= 2.0 + kConstraintTolerance);
  }
  // Times: wall = evaluation + solver.
  CHECK(sol.stats.eval_time_s > 0.0);
  CHECK(sol.stats.solver_time_s + sol.stats.eval_time_s == Approx(sol.stats.wall_time_s));
}

TEST_CASE("reference problem without the k = 0 input-change term: J = 36.994881 in 8 iterations", "[integration][control]") {
  // NMPC-BENCHMARK.md: "Dropping the k = 0 input-change term gives J = 36.994881 in the same iterations."
  MpcScenario sc = NmpcReferenceScenario();
  sc.settings.weights.penalise_first_input_change = false;
  auto mpc = MakeMpc(sc);
  const MpcSolution sol = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  CHECK(sol.stats.status == MpcStatus::kSolved);
  CHECK(sol.stats.iterations == kReferenceIterations);
  CHECK(sol.stats.cost == Approx(36.994881).margin(kReferenceObjectiveTolerance));
}

TEST_CASE("Ipopt's second-order derivative checker finds no error (and catches a wrong Hessian)", "[integration][control][derivatives]") {
  const std::string dir = std::filesystem::temp_directory_path().string();
  SECTION("kinematic, reference problem") {
    const MpcScenario sc = NmpcReferenceScenario();
    MpcSettings s = sc.settings;
    s.horizon_steps = 10;
    const std::string ok = RunIpoptDerivativeChecker(sc.kinematic, s, sc, 1.0, dir + "/safelane_dc_kin.txt");
    CHECK(ok.find("No errors detected by derivative checker.") != std::string::npos);
    const std::string bad = RunIpoptDerivativeChecker(sc.kinematic, s, sc, 1.5, dir + "/safelane_dc_kin_bad.txt");
    CHECK(bad.find("No errors detected by derivative checker.") == std::string::npos);
    CHECK(bad.find("Derivative checker detected") != std::string::npos);
  }
  SECTION("dynamic bicycle, default problem with all constraints") {
    const MpcScenario sc = NmpcDefaultScenario();
    MpcSettings s = sc.settings;
    s.horizon_steps = 10;
    const std::string ok = RunIpoptDerivativeChecker(sc.dynamic, s, sc, 1.0, dir + "/safelane_dc_dyn.txt");
    CHECK(ok.find("No errors detected by derivative checker.") != std::string::npos);
  }
}

TEST_CASE("default problem: max_accel_rate_mps3 bounds every change of the acceleration command", "[integration][control]") {
  // The previous command brakes at 3 m/s^2; the plan wants to return toward 0. Unbounded, the
  // first input changes by more than 0.1 m/s^2 (1 m/s^3 over the 0.1 s step); bounded at
  // 1 m/s^3, no step of the plan does, the first one counted from the previous command.
  MpcScenario sc = DefaultScenarioUntimed();
  sc.u_prev.accel_mps2 = -3.0;
  constexpr double kRate_mps3 = 1.0;
  const auto largest_change = [&](const MpcSolution& sol) {
    double worst = 0.0;
    for (int k = 0; k < sol.inputs.rows(); ++k)
      worst = std::max(worst, std::abs(sol.inputs(k, 1) - (k == 0 ? sc.u_prev.accel_mps2 : sol.inputs(k - 1, 1))));
    return worst;
  };
  const MpcSolution free = MakeMpc(sc)->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(IsSolved(free.stats.status));
  CHECK(largest_change(free) > 2.0 * kRate_mps3 * sc.settings.step_s);
  MpcSettings s = sc.settings;
  s.max_accel_rate_mps3 = kRate_mps3;
  const MpcSolution bounded = MakeMpc(sc, s)->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(IsSolved(bounded.stats.status));
  CHECK(bounded.stats.max_constraint_violation < kConstraintTolerance);
  CHECK(largest_change(bounded) <= kRate_mps3 * s.step_s + kConstraintTolerance);
  // It binds at the first step: the command rises from -3 by the full 0.1 m/s^2.
  CHECK(bounded.inputs(0, 1) == Approx(sc.u_prev.accel_mps2 + kRate_mps3 * s.step_s).margin(1e-4));
  MpcSettings bad = sc.settings;
  bad.max_accel_rate_mps3 = 0.0;
  CHECK_THROWS_AS(bad.Validate(), InvalidParameter);
}

TEST_CASE("default problem: a solved plan satisfies every constraint and bound", "[integration][control]") {
  const MpcScenario sc = DefaultScenarioUntimed();
  auto mpc = MakeMpc(sc);
  const MpcSolution sol = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(IsSolved(sol.stats.status));
  const MpcSettings& s = sc.settings;
  CHECK(sol.stats.max_constraint_violation < kConstraintTolerance);
  CHECK(sol.stats.max_safety_violation < kConstraintTolerance);
  for (int k = 0; k < s.horizon_steps; ++k) {
    const double prev = k == 0 ? sc.u_prev.steering_rad : sol.inputs(k - 1, 0);
    CHECK(std::abs(sol.inputs(k, 0) - prev) <= s.max_steering_rate_radps * s.step_s + kConstraintTolerance);
    CHECK(std::abs(sol.inputs(k, 0)) <= s.max_steering_rad + kConstraintTolerance);
  }
  for (int k = 0; k <= s.horizon_steps; ++k) {
    CHECK(sol.states(k, 1) >= s.min_y_m - kConstraintTolerance);
    CHECK(sol.states(k, 1) <= s.max_y_m + kConstraintTolerance);
  }
  for (int k = 1; k < s.horizon_steps; ++k)
    CHECK(std::abs(sol.states(k, DynamicBicycle::kVx) * sol.states(k, DynamicBicycle::kR)) <=
          s.max_lateral_accel_mps2 + kConstraintTolerance);
}

TEST_CASE("soft safety constraints return the least-unsafe plan and report the violation", "[integration][control]") {
  // An obstacle sitting on the ego's position over the whole horizon, in a single-lane road:
  // no plan keeps the Gipps distance, so the hard version is infeasible and the soft version
  // solves with a positive reported violation.
  MpcScenario sc = DefaultScenarioUntimed();
  sc.settings.min_y_m = -1.0;
  sc.settings.max_y_m = 1.0;
  sc.obstacles = {ConstantSpeedTrack(7, 8.0, 0.0, 25.0)};
  sc.reference = std::make_shared<ConstantLaneReference>(0.0, 25.0);
  auto mpc = MakeMpc(sc);
  const MpcSolution sol = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  CHECK(IsSolved(sol.stats.status));
  CHECK(sol.stats.fallback == MpcFallback::kNone);
  CHECK(sol.stats.max_safety_violation > 0.1);
  CHECK(sol.stats.max_constraint_violation < kConstraintTolerance);  // the hard constraints still hold
  CHECK(sol.inputs(0, 1) < 0.0);  // it brakes to open the gap

  MpcScenario hard = sc;
  hard.settings.safety.soft = false;
  hard.settings.ipopt.max_iter = 200;
  auto mpc_hard = MakeMpc(hard);
  const MpcSolution hs = mpc_hard->Solve(hard.t0_s, hard.x_init, hard.u_prev, *hard.reference, hard.obstacles, MpcStart::kCold);
  CHECK_FALSE(IsSolved(hs.stats.status));
  CHECK(hs.stats.fallback != MpcFallback::kNone);
}

TEST_CASE("a forced failure (iteration limit 1) falls back to a documented safe action", "[integration][control]") {
  MpcScenario sc = NmpcReferenceScenario();
  MpcScenario limited = sc;
  limited.settings.ipopt.max_iter = 1;
  auto mpc = MakeMpc(limited);
  // No previous plan: brake in lane.
  const MpcSolution first = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  CHECK(first.stats.status == MpcStatus::kIterationLimit);
  CHECK(first.stats.fallback == MpcFallback::kBrakeInLane);
  CHECK(first.first_input.steering_rad == 0.0);
  CHECK(first.first_input.accel_mps2 == -limited.settings.fallback_decel_mps2);
  CHECK(first.stats.message.find("fallback") != std::string::npos);
  // With a previous plan (from the controller's own successful solve): the plan shifted by one stage.
  MpcScenario two = sc;
  two.settings.ipopt.max_iter = 3000;
  auto mpc2 = MakeMpc(two);
  const MpcSolution ok = mpc2->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(IsSolved(ok.stats.status));
  // The same controller, now forced to fail: an obstacle right where the ego will be at stage 1
  // (hard keep-out constraints: infeasible).
  const Eigen::VectorXd x1 = ok.states.row(1).transpose();
  std::vector<VehicleTrack> blocked = sc.obstacles;
  blocked[2] = ConstantSpeedTrack(3, x1(0) - 25.0 * 0.1 + 2.5, x1(1), 25.0);
  const MpcSolution fb = mpc2->Solve(sc.t0_s + 0.1, x1, ControlInput{ok.inputs(0, 0), ok.inputs(0, 1)}, *sc.reference,
                                     blocked, MpcStart::kWarm);
  REQUIRE_FALSE(IsSolved(fb.stats.status));
  CHECK(fb.stats.fallback == MpcFallback::kShiftedPlan);
  CHECK(fb.first_input.steering_rad == Approx(ok.inputs(1, 0)));
  CHECK(fb.first_input.accel_mps2 == Approx(ok.inputs(1, 1)));
  CHECK(fb.stats.max_safety_violation > 0.5);  // the fallback's violation is reported
  // Still blocked (the same infeasible problem again): the shifted plan serves
  // max_shifted_plan_fallbacks steps in a row, then the controller brakes in lane (a stale plan
  // is not followed into a changed world).
  const int max_shifts = two.settings.max_shifted_plan_fallbacks;
  REQUIRE(max_shifts >= 1);
  int shifts = 1;
  MpcSolution next = fb;
  for (int step = 2; step <= max_shifts + 1; ++step) {
    next = mpc2->Solve(sc.t0_s + 0.1, x1, ControlInput{ok.inputs(0, 0), ok.inputs(0, 1)}, *sc.reference, blocked,
                       MpcStart::kWarm);
    INFO("repeat " << step << ": " << next.stats.message);
    REQUIRE_FALSE(IsSolved(next.stats.status));
    if (next.stats.fallback == MpcFallback::kShiftedPlan) ++shifts;
  }
  CHECK(shifts == max_shifts);
  CHECK(next.stats.fallback == MpcFallback::kBrakeInLane);
  CHECK(next.first_input.accel_mps2 == -two.settings.fallback_decel_mps2);
}

TEST_CASE("braking in lane steers a drifted car back along the road and inside the Y bounds", "[integration][control]") {
  MpcScenario sc = NmpcDefaultScenario();
  sc.settings.ipopt.max_iter = 1;  // forced failure without a previous plan: brake in lane
  auto mpc = MakeMpc(sc);
  Eigen::VectorXd x = sc.x_init;
  const double heading0_rad = 0.15;               // drifting towards the left edge
  x(1) = sc.settings.max_y_m + 0.3;               // and already 0.3 m beyond the bound
  x(2) = heading0_rad;
  x(3) = 12.0;
  const MpcSolution sol = mpc->Solve(sc.t0_s, x, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(sol.stats.fallback == MpcFallback::kBrakeInLane);
  const MpcSettings& s = sc.settings;
  double prev_rad = sc.u_prev.steering_rad, max_heading_late_rad = 0.0;
  for (int k = 0; k < s.horizon_steps; ++k) {
    const double d = sol.inputs(k, 0);
    CHECK(std::abs(d) <= s.max_steering_rad);
    CHECK(std::abs(d - prev_rad) <= s.max_steering_rate_radps * s.step_s + 1e-12);
    prev_rad = d;
    CHECK(sol.inputs(k, 1) == -s.fallback_decel_mps2);
    if (k >= s.horizon_steps / 2) max_heading_late_rad = std::max(max_heading_late_rad, std::abs(sol.states(k, 2)));
  }
  CHECK(sol.inputs(0, 0) < 0.0);  // steers right, against the drift
  // The heading settles to the lateral loop's small correction towards the bound: within 0.05 rad
  // (0.3 m beyond the bound over the 15 m look-ahead is 0.02 rad) in the second half of the 4 s
  // horizon (heading time constant 0.5 s; the car stops after 3 s at 4 m/s^2).
  CHECK(max_heading_late_rad < 0.05);
  CHECK(sol.states(s.horizon_steps, 2) < 0.0);  // turned back towards the road
  // Steering 0 would have carried it 12^2 / (2 * 4) * sin(0.15) = 2.7 m further left.
  const double y_end_m = sol.states(s.horizon_steps, 1);
  CHECK(y_end_m < x(1) + 0.5);
  CHECK(sol.states(s.horizon_steps, 3) < s.fallback_decel_mps2 * s.step_s);  // stopped (standstill hold)

  // The car now stands outside the Y bound: the next problem keeps it feasible (bounds widened
  // to its position) instead of failing at stage 0.
  MpcScenario free = sc;
  free.settings.ipopt.max_iter = 200;
  free.settings.ipopt.max_wall_time_s = 1e6;  // no time limit under sanitizers
  auto mpc_free = MakeMpc(free);
  Eigen::VectorXd stopped = sol.states.row(s.horizon_steps).transpose();
  stopped(3) = 3.0;
  const MpcSolution next = mpc_free->Solve(sc.t0_s, stopped, sc.u_prev, *sc.reference, {}, MpcStart::kCold);
  INFO(next.stats.message);
  CHECK(IsSolved(next.stats.status));
  for (int k = 0; k <= s.horizon_steps; ++k) CHECK(next.states(k, 1) <= stopped(1) + kConstraintTolerance);
}

TEST_CASE("warm starts are equal or better than cold starts on the reference closed loop", "[integration][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  auto mpc = MakeMpc(sc);
  constexpr int kSteps = 60;  // past t = 4.5 s, where the keep-out constraints become active
  const auto warm = RunClosedLoop(sc, *mpc, kSteps, MpcStart::kWarm);
  const auto cold = RunClosedLoop(sc, *mpc, kSteps, MpcStart::kCold);
  int warm_iters = 0, cold_iters = 0, warm_solved = 0, cold_solved = 0;
  for (const auto& s : warm) {
    warm_iters += s.stats.iterations;
    warm_solved += IsSolved(s.stats.status);
    CHECK(s.stats.warm_started == (&s != &warm.front()));
  }
  for (const auto& s : cold) {
    cold_iters += s.stats.iterations;
    cold_solved += IsSolved(s.stats.status);
  }
  CHECK(warm_solved == kSteps);
  CHECK(warm_solved >= cold_solved);
  CHECK(warm_iters <= cold_iters);
}

TEST_CASE("a change of obstacle set between steps rebuilds the NLP and still warm-starts the states", "[integration][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  auto mpc = MakeMpc(sc);
  const MpcSolution a = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles);
  REQUIRE(IsSolved(a.stats.status));
  CHECK(a.stats.rebuilt);
  std::vector<VehicleTrack> fewer(sc.obstacles.begin(), sc.obstacles.begin() + 2);
  const Eigen::VectorXd x1 = a.states.row(1).transpose();
  const ControlInput u0{a.inputs(0, 0), a.inputs(0, 1)};
  const MpcSolution b = mpc->Solve(0.1, x1, u0, *sc.reference, fewer);
  CHECK(IsSolved(b.stats.status));
  CHECK(b.stats.rebuilt);
  CHECK(b.stats.warm_started);  // the shifted x, u are still used (slacks and multipliers are not)
  const MpcSolution c = mpc->Solve(0.1, x1, u0, *sc.reference, fewer);
  CHECK_FALSE(c.stats.rebuilt);
}

TEST_CASE("obstacles leaving a soft NLP keep the multipliers of the others and a new one drops them", "[integration][control]") {
  // The slacks and keep-out rows are per obstacle and stage: when obstacles leave, the rest's
  // multipliers move to their new places and the start stays primal-dual; a new obstacle's rows
  // would start from nothing, so the start is primal (states and inputs shifted).
  const MpcScenario sc = DefaultScenarioUntimed();
  REQUIRE(sc.obstacles.size() >= 2);
  const double t1 = sc.t0_s + sc.settings.step_s;
  // Both converge to Ipopt's tol on the same optimum along different paths; as the omitted
  // obstacles' test above.
  constexpr double kSameOptimum_m = 1e-4;
  const auto next_step = [&](const std::vector<VehicleTrack>& first, const std::vector<VehicleTrack>& then) {
    auto mpc = MakeMpc(sc);
    const MpcSolution a = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, first);
    REQUIRE(IsSolved(a.stats.status));
    const Eigen::VectorXd x1 = a.states.row(1).transpose();
    const ControlInput u0{a.inputs(0, 0), a.inputs(0, 1)};
    const MpcSolution b = mpc->Solve(t1, x1, u0, *sc.reference, then);
    REQUIRE(IsSolved(b.stats.status));
    CHECK(b.stats.rebuilt);
    CHECK(b.stats.warm_started);
    const MpcSolution cold = MakeMpc(sc)->Solve(t1, x1, u0, *sc.reference, then, MpcStart::kCold);
    REQUIRE(IsSolved(cold.stats.status));
    CHECK((b.states - cold.states).cwiseAbs().maxCoeff() < kSameOptimum_m);
    CHECK((b.inputs - cold.inputs).cwiseAbs().maxCoeff() < kSameOptimum_m);
    return b.stats.multipliers_warm_started;
  };
  const std::vector<VehicleTrack>& all = sc.obstacles;
  CHECK(next_step(all, std::vector<VehicleTrack>(all.begin(), all.end() - 1)));  // the last leaves
  CHECK(next_step(all, std::vector<VehicleTrack>(all.begin() + 1, all.end())));  // the first leaves
  CHECK_FALSE(next_step(std::vector<VehicleTrack>(all.begin(), all.end() - 1), all));  // one enters
  CHECK(next_step(all, {all.back()}));  // all but the last leave
}

TEST_CASE("the multipliers of the obstacles kept move to their places in the smaller NLP", "[unit][control]") {
  using control_internal::KeepObstacleEntries;
  using control_internal::KeptObstacles;
  CHECK(KeptObstacles({7, 3, 9}, {7, 9}) == std::vector<int>{0, 2});
  CHECK(KeptObstacles({7, 3, 9}, {3}) == std::vector<int>{1});
  CHECK(KeptObstacles({7, 3, 9}, {7, 3, 9}) == std::vector<int>{0, 1, 2});
  CHECK(KeptObstacles({7, 3, 9}, {9, 7}).size() == 1);  // another order: not a subset in order
  CHECK(KeptObstacles({7, 3}, {7, 5}).size() == 1);     // a new obstacle
  // Two base entries, then N = 2 stages x 3 obstacles: entry = 10 k + o; keep obstacles 0 and 2.
  const std::vector<double> v = {-1.0, -2.0, 0.0, 1.0, 2.0, 10.0, 11.0, 12.0};
  CHECK(KeepObstacleEntries(v, 2, 2, 3, {0, 2}) == std::vector<double>{-1.0, -2.0, 0.0, 2.0, 10.0, 12.0});
  CHECK(KeepObstacleEntries(v, 2, 2, 3, {1}) == std::vector<double>{-1.0, -2.0, 1.0, 11.0});
}

TEST_CASE("KeepOutCanBind: an obstacle at least b from the whole Y band at every stage cannot bind", "[unit][control]") {
  using control_internal::KeepOutCanBind;
  using control_internal::KeepOutSemiAxisY;
  const MpcSettings s = NmpcDefaultScenario().settings;
  const VehicleGeometry car;
  const double b = KeepOutSemiAxisY(s, car.width_m);
  CHECK(b == Approx(0.5 * s.ego_geometry.width_m + 0.5 * car.width_m + s.safety.lateral_margin_m));
  const double lo = -1.2, hi = 1.2;
  // Closed form: g >= 1 for every admissible Y iff the distance to the band is >= b.
  CHECK_FALSE(KeepOutCanBind(s, 0.0, lo, hi, ConstantSpeedTrack(1, 10.0, hi + b + 0.01, 25.0, car)));
  CHECK_FALSE(KeepOutCanBind(s, 0.0, lo, hi, ConstantSpeedTrack(1, 10.0, lo - b - 0.01, 25.0, car)));
  CHECK(KeepOutCanBind(s, 0.0, lo, hi, ConstantSpeedTrack(1, 10.0, hi + b - 0.01, 25.0, car)));
  CHECK(KeepOutCanBind(s, 0.0, lo, hi, ConstantSpeedTrack(1, 10.0, 0.0, 25.0, car)));  // in the band
  // A car that comes toward the band only at the end of the horizon can bind.
  const double T = s.horizon_steps * s.step_s;
  Trajectory drifting;
  drifting.Append({0.0, 10.0, hi + b + 2.0, 0.0, 25.0});
  drifting.Append({T - s.step_s, 10.0 + 25.0 * (T - s.step_s), hi + b + 2.0, 0.0, 25.0});
  drifting.Append({T, 10.0 + 25.0 * T, hi + b - 0.5, 0.0, 25.0});
  CHECK(KeepOutCanBind(s, 0.0, lo, hi, VehicleTrack{2, car, drifting}));
  // A wider obstacle has a wider keep-out region.
  VehicleGeometry truck = car;
  truck.width_m = 2.5;
  CHECK(KeepOutCanBind(s, 0.0, lo, hi, ConstantSpeedTrack(3, 10.0, hi + b + 0.01, 25.0, truck)));
}

TEST_CASE("leaving out obstacles that cannot bind changes neither the plan nor its cost", "[integration][control]") {
  // The default problem plus a car two lanes to the left of the road's band: its keep-out
  // constraint holds for every admissible Y, so the NLP without it has the same optimum.
  MpcScenario sc = DefaultScenarioUntimed();
  const double b = control_internal::KeepOutSemiAxisY(sc.settings, VehicleGeometry{}.width_m);
  sc.obstacles.push_back(ConstantSpeedTrack(99, 5.0, sc.settings.max_y_m + b + 0.5, 24.0));
  MpcScenario all = sc;
  all.settings.safety.omit_unreachable_obstacles = false;
  auto omit = MakeMpc(sc);
  auto keep = MakeMpc(all);
  const MpcSolution a = omit->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  const MpcSolution c = keep->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  REQUIRE(IsSolved(a.stats.status));
  REQUIRE(IsSolved(c.stats.status));
  CHECK(a.stats.obstacles_omitted == 1);
  CHECK(a.stats.obstacles_in_nlp == static_cast<int>(sc.obstacles.size()) - 1);
  CHECK(c.stats.obstacles_omitted == 0);
  // Both converge to Ipopt's tol (1e-6) on the same optimum along different barrier paths
  // (measured: 2.5e-6 m apart); 1e-4 leaves a factor of 40 for other compilers and BLAS.
  constexpr double kSameOptimum_m = 1e-4;
  CHECK((a.states - c.states).cwiseAbs().maxCoeff() < kSameOptimum_m);
  CHECK((a.inputs - c.inputs).cwiseAbs().maxCoeff() < kSameOptimum_m);
  // The costs differ by the extra obstacle's slack penalty only: at an interior-point solution
  // each of its N slacks sits near mu (~1e-8), times rho_1 = 1e3.
  const double slack_cost_bound = sc.settings.horizon_steps * sc.settings.safety.l1_penalty * 1e-7;
  CHECK(std::abs(a.stats.cost - c.stats.cost) < slack_cost_bound);
}

TEST_CASE("the controller refuses use from another thread", "[integration][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  auto mpc = MakeMpc(sc);
  bool threw = false;
  std::thread t([&] {
    try {
      mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles);
    } catch (const std::logic_error&) {
      threw = true;
    }
  });
  t.join();
  CHECK(threw);
}
TEST_CASE("the MPC refuses a prediction model whose RK4 step is unstable", "[unit][control]") {
  const MpcScenario sc = NmpcDefaultScenario();
  const DynamicBicycle plant_blend(VehicleParameters::Bmw320i());  // 1-3 m/s: unstable below 7.7 m/s at 0.1 s
  try {
    NonlinearMpc mpc(plant_blend, sc.settings);
    FAIL("no exception");
  } catch (const InvalidParameter& e) {
    CHECK(e.field() == "mpc.rk4_substeps");
    CHECK(std::string(e.what()).find("rk4_substeps >= 3") != std::string::npos);
  }
  MpcSettings three = sc.settings;
  three.rk4_substeps = 3;
  CHECK_NOTHROW(NonlinearMpc(plant_blend, three));
  CHECK_NOTHROW(NonlinearMpc(DynamicBicycle(VehicleParameters::Bmw320i(), MpcDynamicBicycleOptions()), sc.settings));
}

TEST_CASE("cold solves converge at low speed with the MPC's prediction model", "[integration][control]") {
  // With the plant's 1-3 m/s blend and one RK4 step, these took 140-300 iterations or failed.
  // The speed along the road (the default) makes the cost nonlinear in the heading: these
  // solves took 19-99 iterations with it (2026-12-18) and 18-59 with the body speed.
  for (const bool along_road : {false, true}) {
    MpcScenario sc = NmpcDefaultScenario();
    sc.settings.ipopt.max_wall_time_s = 1e6;  // iterations only (sanitizer builds are slow)
    sc.settings.weights.speed_along_road = along_road;
    auto mpc = MakeMpc(sc);
    for (double v : {1.0, 3.0, 5.0, 7.0}) {
      for (double y : {0.0, 4.0}) {
        Eigen::VectorXd x = sc.x_init;
        x(1) = y;
        x(3) = v;
        const MpcSolution sol = mpc->Solve(sc.t0_s, x, sc.u_prev, *sc.reference, {}, MpcStart::kCold);
        INFO("along the road: " << along_road << ", v = " << v << " m/s, y = " << y << " m: " << sol.stats.message);
        CHECK(IsSolved(sol.stats.status));  // max_iter is 100
        if (!along_road) CHECK(sol.stats.iterations <= 70);  // 18-59 measured
      }
    }
  }
}

TEST_CASE("an acceptable stop still meets acceptable_constr_viol_tol (the closed loop's early termination)", "[integration][control]") {
  // Every optimality test loosened so that only the constraint tolerance decides when an
  // iterate is acceptable. The warm start comes from a plan the car has drifted 0.3 m off
  // (x_0 moved, x_1 not): the start violates its first dynamics constraint by about that much.
  const MpcScenario sc = DefaultScenarioUntimed();
  constexpr double kDrift_m = 0.3;
  constexpr double kViolTol = 1e-4;  // the closed loop's (ClosedLoopMpcSettings)
  for (const double viol_tol : {kViolTol, 1e10}) {
    MpcSettings s = sc.settings;
    s.ipopt.acceptable_iter = 1;
    s.ipopt.acceptable_tol = 1e10;
    s.ipopt.numeric_options = {{"acceptable_compl_inf_tol", 1e10}, {"acceptable_dual_inf_tol", 1e10}};
    s.ipopt.acceptable_constr_viol_tol = viol_tol;
    auto mpc = MakeMpc(sc, s);
    const MpcSolution first = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
    REQUIRE(IsSolved(first.stats.status));
    Eigen::VectorXd x1 = first.states.row(1).transpose();
    x1(1) += kDrift_m;
    const MpcSolution next = mpc->Solve(sc.t0_s + sc.settings.step_s, x1, ControlInput{first.inputs(0, 0), first.inputs(0, 1)},
                                        *sc.reference, sc.obstacles, MpcStart::kWarm);
    INFO("acceptable_constr_viol_tol = " << viol_tol << ": " << next.stats.message);
    REQUIRE(IsSolved(next.stats.status));
    CHECK(next.stats.status == MpcStatus::kSolvedAcceptable);
    if (viol_tol == kViolTol)
      CHECK(next.stats.max_constraint_violation <= kViolTol);
    else  // accepted at once: the drift is still in the plan, so the tolerance is what held it
      CHECK(next.stats.max_constraint_violation > 0.1 * kDrift_m);
  }
}

TEST_CASE("the inequality slacks' warm-start pushes reach Ipopt: a tight push keeps a shifted optimum near the solution", "[integration][control]") {
  // Along the default problem's closed loop some inequality rows (steering rate, lateral
  // acceleration, Gipps distances) are active at the shifted optimum. Ipopt's implicit slack
  // push (1e-2, its slack_bound_push, when the option is not given) moves their slacks off the
  // shifted solution; IpoptSettings' 1e-6 does not. Measured over these steps:
  // 307 iterations at 1e-2, 194 at 1e-6, every step solved in both; a push that never reached
  // Ipopt would make the two runs identical.
  constexpr int kSteps = 60;
  MpcScenario sc = DefaultScenarioUntimed();
  auto iterations_with = [&](double push) {
    MpcSettings s = sc.settings;
    s.ipopt.warm_start_slack_bound_push = push;
    s.ipopt.warm_start_slack_bound_frac = push;
    auto mpc = MakeMpc(sc, s);
    int iterations = 0, solved = 0;
    for (const auto& step : RunClosedLoop(sc, *mpc, kSteps, MpcStart::kWarm)) {
      iterations += step.stats.iterations;
      solved += IsSolved(step.stats.status);
    }
    CHECK(solved == kSteps);
    return iterations;
  };
  const int loose = iterations_with(1e-2);
  const int tight = iterations_with(IpoptSettings().warm_start_slack_bound_push);
  INFO("iterations: slack push 1e-2 " << loose << ", default " << tight);
  CHECK(tight < loose);
}

TEST_CASE("The BLAS recorded with results is the library MUMPS' dgemm_ calls reach", "[integration][control]") {
  const std::string blas = LoadedBlasLibrary();  // this binary links Ipopt, hence MUMPS and a BLAS
  INFO(blas);
  REQUIRE(std::filesystem::is_regular_file(blas));
  CHECK_FALSE(std::filesystem::is_symlink(blas));  // the alternative's links resolved: which BLAS it is
  CHECK(std::filesystem::path(blas).filename().string().find("blas") != std::string::npos);
  void* handle = ::dlopen(blas.c_str(), RTLD_NOW | RTLD_NOLOAD);  // loaded already, not loaded here
  REQUIRE(handle != nullptr);
  CHECK(::dlsym(handle, "dgemm_") == ::dlsym(RTLD_DEFAULT, "dgemm_"));
  ::dlclose(handle);
  CHECK(MumpsBlasLine().find(blas) != std::string::npos);
}

namespace {
// The figures of a benchmark run that are a function of the problem alone (docs/mpc.md, "What
// is reproducible"): everything but the timings and the deadline counts made from them.
void RequireSameWork(const MpcRunSummary& a, const MpcRunSummary& b) {
  CHECK(a.solves == b.solves);
  CHECK(a.solved == b.solved);
  CHECK(a.fallbacks == b.fallbacks);
  CHECK(a.status == b.status);
  CHECK(a.statuses == b.statuses);
  CHECK(a.iterations_total == b.iterations_total);
  CHECK(a.iterations_first == b.iterations_first);
  CHECK(a.iterations_median == b.iterations_median);
  CHECK(a.objective == b.objective);  // bit for bit: the same arithmetic in the same order
  CHECK(a.max_safety_violation == b.max_safety_violation);
  CHECK(a.max_constraint_violation == b.max_constraint_violation);
}
bool HasStatus(const MpcRunSummary& r, const std::string& status) {
  for (const auto& [name, count] : r.statuses)
    if (name == status && count > 0) return true;
  return false;
}
}  // namespace

TEST_CASE("the NMPC benchmark's solves and iterations do not depend on the machine's speed", "[integration][control]") {
  // A machine too slow for the default problem's 80 ms controller limit is, to the solver, the
  // same as a limit far below every solve's time: 1 microsecond here, so every solve is late.
  constexpr double kEverySolveLate_s = 1e-6;
  constexpr int kSteps = 3, kColdRepeats = 2;
  const MpcScenario normal = NmpcDefaultScenario();
  REQUIRE(normal.closed_loop_settings.ipopt.max_wall_time_s == kControllerWallClockLimit_s);
  MpcScenario slow_machine = normal;
  slow_machine.settings.ipopt.max_wall_time_s = kEverySolveLate_s;
  slow_machine.closed_loop_settings.ipopt.max_wall_time_s = kEverySolveLate_s;

  const MpcBenchmarkCases a = RunMpcBenchmark(normal, kSteps, kColdRepeats);
  const MpcBenchmarkCases b = RunMpcBenchmark(slow_machine, kSteps, kColdRepeats);
  CHECK_FALSE(a.depends_on_wall_clock);
  CHECK_FALSE(b.depends_on_wall_clock);
  RequireSameWork(a.cold, b.cold);
  RequireSameWork(a.closed_loop_warm, b.closed_loop_warm);
  RequireSameWork(a.closed_loop_cold, b.closed_loop_cold);
  CHECK(a.final_state_warm == b.final_state_warm);
  CHECK(a.cold.solved == kColdRepeats);
  CHECK(a.closed_loop_warm.solved == kSteps);
  // The limit is counted against, not applied: every solve of the "slow" run is over it.
  CHECK(a.deadlines.controller_limit_s == kControllerWallClockLimit_s);
  CHECK(a.deadlines.period_s == normal.closed_loop_settings.step_s);
  CHECK(b.deadlines.controller_limit_s == kEverySolveLate_s);
  CHECK(b.cold.over_controller_limit == kColdRepeats);
  CHECK(b.closed_loop_warm.over_controller_limit == kSteps);

  // Applied as the solver's limit (what the benchmark did before), the same slowness changes
  // the statuses: the run above would not have been reproducible.
  const MpcBenchmarkCases limited = RunMpcBenchmark(normal, kSteps, kColdRepeats, kEverySolveLate_s);
  CHECK(limited.depends_on_wall_clock);
  CHECK(HasStatus(limited.cold, "time_limit"));
  CHECK(limited.cold.solved < a.cold.solved);
}

TEST_CASE("IpoptSettings::DependsOnWallClock: a wall-clock limit or Ipopt's max_cpu_time", "[unit][control]") {
  IpoptSettings s;
  CHECK_FALSE(s.DependsOnWallClock());
  s.max_wall_time_s = kControllerWallClockLimit_s;
  CHECK(s.DependsOnWallClock());
  s.max_wall_time_s = kNoWallClockLimit_s;
  s.numeric_options.emplace_back("max_cpu_time", 0.05);
  CHECK(s.DependsOnWallClock());
  s.numeric_options.clear();
  s.integer_options.emplace_back("max_cpu_time", 1);
  CHECK(s.DependsOnWallClock());
  s.integer_options.clear();
  s.numeric_options.emplace_back("max_cpu_time", kNoWallClockLimit_s);  // Ipopt's default: no limit
  CHECK_FALSE(s.DependsOnWallClock());
}

TEST_CASE("warm_start_primal_above_violation: a shifted start that breaks a hard row is warm-started primal", "[integration][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  const auto run = [&](double threshold) {
    MpcSettings s = sc.closed_loop_settings;
    s.ipopt.warm_start_primal_above_violation = threshold;
    auto mpc = MakeMpc(sc, s);
    const MpcSolution ok = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
    REQUIRE(IsSolved(ok.stats.status));
    // A vehicle right where the plan puts the ego at stage 1: the shifted start is inside its
    // hard keep-out ellipse (violation of order 1).
    const Eigen::VectorXd x1 = ok.states.row(1).transpose();
    std::vector<VehicleTrack> blocked = sc.obstacles;
    blocked[2] = ConstantSpeedTrack(3, x1(0) - 25.0 * 0.1 + 2.5, x1(1), 25.0);
    return mpc->Solve(sc.t0_s + 0.1, x1, ControlInput{ok.inputs(0, 0), ok.inputs(0, 1)}, *sc.reference, blocked,
                      MpcStart::kWarm);
  };
  const MpcSolution always_tried = run(kMpcInfinity);
  INFO(always_tried.stats.message);
  CHECK(always_tried.stats.attempts == 2);  // the primal-dual attempt, then the primal retry
  const MpcSolution skipped = run(1e-2);
  INFO(skipped.stats.message);
  CHECK(skipped.stats.attempts == 1);
  CHECK(skipped.stats.warm_started);
  CHECK_FALSE(skipped.stats.multipliers_warm_started);
  CHECK(skipped.stats.message.find("no primal-dual attempt") != std::string::npos);
  // Below the threshold nothing changes: the reference closed loop's ordinary steps keep the
  // primal-dual start (the shifted optimum is feasible to rounding).
  MpcSettings s = sc.closed_loop_settings;
  s.ipopt.warm_start_primal_above_violation = 1e-2;
  auto mpc = MakeMpc(sc, s);
  const std::vector<ClosedLoopStep> loop = RunClosedLoop(sc, *mpc, 5, MpcStart::kWarm);
  for (std::size_t k = 1; k < loop.size(); ++k) CHECK(loop[k].stats.multipliers_warm_started);
}

TEST_CASE("primal_mu_max changes how the primal attempts get to the optimum, not the optimum", "[integration][control]") {
  const MpcScenario sc = DefaultScenarioUntimed();
  const auto cold = [&](double primal_mu_max) {
    MpcSettings s = sc.settings;
    s.ipopt.primal_mu_max = primal_mu_max;
    return MakeMpc(sc, s)->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
  };
  const MpcSolution free = cold(kMpcInfinity);
  const MpcSolution capped = cold(sc.settings.ipopt.mu_init);
  REQUIRE(IsSolved(free.stats.status));
  REQUIRE(IsSolved(capped.stats.status));
  // Both stop within Ipopt's tol (1e-6, scaled) of the same local optimum.
  CHECK(capped.stats.cost == Approx(free.stats.cost).epsilon(1e-5));
  CHECK((capped.states - free.states).cwiseAbs().maxCoeff() < 1e-3);
}

TEST_CASE("primal_mu_max reaches Ipopt for the primal attempts and is taken off for the primal-dual ones", "[integration][control]") {
  // Ipopt lists the options it was given at every optimisation (print_user_options): the cold
  // start's list must hold mu_max, the next (primal-dual) warm start's must not, since a given
  // mu_max replaces Ipopt's own bound.
  const MpcScenario sc = DefaultScenarioUntimed();
  const std::string log = (std::filesystem::temp_directory_path() / "safelane_mu_cap_options.txt").string();
  MpcSettings s = sc.settings;
  s.ipopt.warm_start_multipliers = true;
  s.ipopt.primal_mu_max = s.ipopt.mu_init;
  s.ipopt.string_options.push_back({"output_file", log});
  s.ipopt.string_options.push_back({"print_user_options", "yes"});
  s.ipopt.integer_options.push_back({"file_print_level", 5});
  {
    auto mpc = MakeMpc(sc, s);
    const MpcSolution first = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, *sc.reference, sc.obstacles, MpcStart::kCold);
    REQUIRE(IsSolved(first.stats.status));
    const Eigen::VectorXd x1 = first.states.row(1).transpose();
    const MpcSolution next = mpc->Solve(sc.t0_s + s.step_s, x1, ControlInput{first.inputs(0, 0), first.inputs(0, 1)},
                                        *sc.reference, sc.obstacles, MpcStart::kWarm);
    REQUIRE(next.stats.multipliers_warm_started);
    REQUIRE(next.stats.attempts == 1);
  }
  const std::string text = ReadFile(log);
  std::filesystem::remove(log);
  const std::string list_start = "List of user-set options:";
  const std::size_t first_list = text.find(list_start);
  REQUIRE(first_list != std::string::npos);
  const std::size_t second_list = text.find(list_start, first_list + 1);
  REQUIRE(second_list != std::string::npos);
  // Each list ends where the optimisation's own output begins.
  const std::string list_end = "This is Ipopt version";
  const auto list_at = [&](std::size_t at) { return text.substr(at, text.find(list_end, at) - at); };
  const std::string cold_options = list_at(first_list), warm_options = list_at(second_list);
  INFO(cold_options);
  INFO(warm_options);
  CHECK(cold_options.find("mu_max ") != std::string::npos);
  CHECK(warm_options.find("mu_max ") == std::string::npos);
  CHECK(warm_options.find("tol ") != std::string::npos);  // the options given anew include the base ones
}

TEST_CASE("MpcStart::kTrackReference: a change starts from the tracking guess or the shifted plan, whichever costs less", "[integration][control]") {
  // The reference jumps a lane to the left at the second step of a controller that kept its lane
  // at the first.
  const MpcScenario sc = DefaultScenarioUntimed();
  constexpr double kLaneWidth_m = 3.75;
  const double y0_m = sc.x_init(1);
  const ConstantLaneReference keep(y0_m, 25.0), left(y0_m + kLaneWidth_m, 25.0);
  const auto second_step = [&](MpcStart start, const std::vector<VehicleTrack>& obstacles) {
    auto mpc = MakeMpc(sc);
    const MpcSolution first = mpc->Solve(sc.t0_s, sc.x_init, sc.u_prev, keep, obstacles, MpcStart::kCold);
    REQUIRE(IsSolved(first.stats.status));
    const Eigen::VectorXd x1 = first.states.row(1).transpose();
    return mpc->Solve(sc.t0_s + sc.settings.step_s, x1, ControlInput{first.inputs(0, 0), first.inputs(0, 1)}, left,
                      obstacles, start);
  };
  SECTION("an empty road: the guess drives the change and reaches the shifted start's optimum") {
    const MpcSolution tracked = second_step(MpcStart::kTrackReference, {});
    const MpcSolution shifted = second_step(MpcStart::kWarm, {});
    INFO(tracked.stats.message);
    REQUIRE(IsSolved(tracked.stats.status));
    REQUIRE(IsSolved(shifted.stats.status));
    CHECK(tracked.stats.reference_started);
    CHECK(tracked.stats.message.find("reference-tracking start") != std::string::npos);
    CHECK_FALSE(shifted.stats.reference_started);
    CHECK(tracked.stats.cost == Approx(shifted.stats.cost).epsilon(1e-4));
  }
  SECTION("a car beside the ego in the new lane: driving into it costs more, the shifted plan is the start") {
    const std::vector<VehicleTrack> beside = {ConstantSpeedTrack(1, sc.x_init(0), y0_m + kLaneWidth_m, 25.0)};
    const MpcSolution tracked = second_step(MpcStart::kTrackReference, beside);
    INFO(tracked.stats.message);
    CHECK_FALSE(tracked.stats.reference_started);
    CHECK(tracked.stats.warm_started);
  }
}
