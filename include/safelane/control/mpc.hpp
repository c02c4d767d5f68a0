#pragma once
// Nonlinear model predictive control on Ipopt (Waechter & Biegler, Math. Program. 106, 2006),
// multiple shooting with RK4 (docs/mpc.md). One controller for every vehicle model of the
// toolkit (DynamicBicycle by default, KinematicBicycle) and every predictor: obstacles come in
// as predicted VehicleTracks, so LSTM-MPC, NIO-MPC and CV-MPC differ only in the predictor.
//
// Decision variables w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N, s] (s: safety slacks).
// Constraints: x_0 = x_init; x_{k+1} = RK4(x_k, u_k); input, steering-rate and road-edge bounds;
// a lateral-acceleration limit; per stage and obstacle a keep-out region
//   ((X - X_o) / a)^2 + ((Y - Y_o) / b)^p >= 1 - s,  s >= 0,
// with a the Gipps safe distance with body length (a function of the ego speed) and b the
// half widths plus a margin (or fixed a, b: the ellipses of the NMPC reference problem).
//
// Thread safety: Ipopt and MUMPS are not thread-safe (TOOLCHAIN.md). Every NonlinearMpc holds
// the process-wide Ipopt lock (a recursive mutex) for its whole life, from creating its
// IpoptApplication to destroying it: a second thread constructing a NonlinearMpc blocks until
// all controllers of the first thread are gone. A controller must be used and destroyed by the
// thread that created it (Solve throws std::logic_error otherwise). Run parallel work in
// separate processes.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "safelane/control/reference.hpp"
#include "safelane/core/geometry.hpp"
#include "safelane/core/state.hpp"
#include "safelane/core/trajectory.hpp"
#include "safelane/dynamics/dynamic_bicycle.hpp"
#include "safelane/dynamics/kinematic_bicycle.hpp"
#include "safelane/safety/gipps.hpp"
#include "safelane/core/fields.hpp"

namespace safelane {

constexpr double kMpcInfinity = std::numeric_limits<double>::infinity();

/// Cost weights (docs/mpc.md). The defaults are the NMPC reference problem's weights
/// (NMPC-BENCHMARK.md): J = sum_k w_y (Y_k - y_ref)^2 + w_psi (psi_k - psi_ref)^2 +
/// w_v (v_k - v_ref)^2 + w_delta delta_k^2 + w_a a_k^2 + w_ddelta (delta_k - delta_{k-1})^2 +
/// w_da (a_k - a_{k-1})^2, k = 0..N-1, u_{-1} = u_prev, plus terminal_factor times the state
/// terms at k = N.
struct MpcWeights {
  double lateral_offset = 1.0;   ///< w_y [1/m^2]
  double heading = 10.0;         ///< w_psi [1/rad^2]
  double speed = 0.5;            ///< w_v [s^2/m^2]
  /// The speed term tracks the speed along the road, v cos psi (dynamic model: v_x cos psi),
  /// instead of the body speed v. With the body speed a car held back by a keep-out constraint
  /// keeps its speed (and its cost) up by weaving across its lane, covering less road at the
  /// same v. false: the reference problem's cost (NMPC-BENCHMARK.md).
  bool speed_along_road = false;
  double steering = 5.0;         ///< w_delta [1/rad^2]
  double accel = 0.1;            ///< w_a [s^4/m^2]
  double steering_change = 50.0; ///< w_ddelta, per step [1/rad^2]
  double accel_change = 1.0;     ///< w_da, per step [s^4/m^2]
  double terminal_factor = 0.0;  ///< multiplies the state weights at k = N (0: no terminal cost)
  bool penalise_first_input_change = true;  ///< include the k = 0 terms (u_0 - u_prev)
  /// Multiplies w_da in the k = 0 term, (a_0 - a_prev)^2: the change of the command that is
  /// applied. Above 1 it filters the step a changed forecast asks of the applied command while
  /// the plan behind it may still change its acceleration at w_da (docs/closed-loop.md, "Jerk").
  double first_accel_change_factor = 1.0;
  void Validate(const std::string& prefix = "weights") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("lateral_offset", s.lateral_offset);
    v("heading", s.heading);
    v("speed", s.speed);
    v("speed_along_road", s.speed_along_road);
    v("steering", s.steering);
    v("accel", s.accel);
    v("steering_change", s.steering_change);
    v("accel_change", s.accel_change);
    v("terminal_factor", s.terminal_factor);
    v("penalise_first_input_change", s.penalise_first_input_change);
    v("first_accel_change_factor", s.first_accel_change_factor);
  }
};

/// The keep-out constraints against predicted obstacles.
struct MpcSafetyOptions {
  enum class Kind {
    kGipps,    ///< a = Gipps safe distance with body length (function of the ego speed), b = half widths + margin
    kEllipse,  ///< fixed semi-axes a, b (the NMPC reference problem)
  };
  Kind kind = Kind::kGipps;
  GippsParameters gipps;                ///< for kGipps
  double lateral_margin_m = 0.3;        ///< kGipps: b = (W_ego + W_obstacle) / 2 + margin (project choice)
  /// kGipps: a reaches the Gipps distance's floor (L_l + L_f)/2 + d_0 smoothly over about this
  /// width [m] (at most half of it above the exact distance); 0: the exact, kinked max, on which
  /// Ipopt can cycle (project choice; docs/mpc.md).
  double gipps_floor_smoothing_m = 1.0;
  int lateral_exponent = 4;             ///< p (even, 2..16): 4 keeps nearly the full Gipps gap while laterally overlapping
  /// kGipps: at a stage where the ego's Y bounds keep it from getting beside the obstacle
  /// (|Y - Y_o| < b everywhere between them: a car ahead in the lane the ego is confined to)
  /// the constraint is the longitudinal |dx| >= a alone. The lateral term would otherwise reward
  /// sliding toward a bound whenever the slack is active, which cannot make the car safe; it
  /// made a car braking behind a truck weave across its lane (docs/closed-loop.md).
  bool keep_behind_when_beside_unreachable = true;
  /// Leave out of the NLP every obstacle whose keep-out constraint cannot bind within the Y
  /// bounds of the solve (at least b from the whole band at every stage: a car two lanes away,
  /// or in the next lane while the ego is confined to its own). Exact: the feasible set and the
  /// optimum are the same; every KKT system is smaller. SolveStats::obstacles_omitted counts them.
  bool omit_unreachable_obstacles = true;
  double ellipse_semi_axis_x_m = 6.0;   ///< kEllipse: a
  double ellipse_semi_axis_y_m = 2.2;   ///< kEllipse: b
  bool soft = true;                     ///< slacks with an L1 + quadratic penalty (false: hard constraints)
  double l1_penalty = 1.0e3;            ///< rho_1 per unit slack (exact penalty: larger than any multiplier)
  double quadratic_penalty = 1.0e3;     ///< rho_2 per unit slack squared
  void Validate(const std::string& prefix = "safety") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v.Enum("kind", s.kind,
           FieldEnumNames<MpcSafetyOptions::Kind>{{"gipps", MpcSafetyOptions::Kind::kGipps},
                                             {"ellipse", MpcSafetyOptions::Kind::kEllipse}});
    v("gipps", s.gipps);
    v("lateral_margin_m", s.lateral_margin_m);
    v("lateral_exponent", s.lateral_exponent);
    v("gipps_floor_smoothing_m", s.gipps_floor_smoothing_m);
    v("keep_behind_when_beside_unreachable", s.keep_behind_when_beside_unreachable);
    v("omit_unreachable_obstacles", s.omit_unreachable_obstacles);
    v("ellipse_semi_axis_x_m", s.ellipse_semi_axis_x_m);
    v("ellipse_semi_axis_y_m", s.ellipse_semi_axis_y_m);
    v("soft", s.soft);
    v("l1_penalty", s.l1_penalty);
    v("quadratic_penalty", s.quadratic_penalty);
  }
};

/// A wall-clock limit at or above this is no limit: IpoptSettings::max_wall_time_s's default.
inline constexpr double kNoWallClockLimit_s = 1e6;
/// The wall-clock limit of the toolkit's dynamic-bicycle controller (MpcSettings::DynamicDefault):
/// within the 0.1 s control period, with room for the rest of a control step.
inline constexpr double kControllerWallClockLimit_s = 0.08;

/// Real-time mode (docs/mpc.md, "Real-time mode"): every solve stops at a deadline inside the
/// control period, and a solve stopped by it still returns Ipopt's best iterate when one satisfies
/// the dynamics and the hard constraints (MpcFallback::kDeadlineIterate), else the previous plan
/// shifted by one stage, else the braking fallback. Off by default: what a solve returns then
/// depends on the machine's speed (IpoptSettings::DependsOnWallClock), and the comparison's results
/// must not.
struct MpcRealTimeOptions {
  bool enabled = false;
  /// Wall-clock budget of one Solve call, from its start (Ipopt stops at the first iteration that
  /// ends after it, so a solve can overrun it by one iteration). Half the 0.1 s control
  /// period leaves the other half for prediction, decision and the rest of the step (project choice).
  double deadline_s = 0.05;
  /// An iterate is usable when its largest unscaled constraint violation (dynamics, x_0, steering
  /// rate, lateral acceleration, keep-out rows with their slacks) is at most this; the bounds hold
  /// at every interior-point iterate. The closed loop's acceptable_constr_viol_tol.
  double max_violation = 1e-4;
  void Validate(const std::string& prefix = "real_time") const;

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("enabled", s.enabled);
    v("deadline_s", s.deadline_s);
    v("max_violation", s.max_violation);
  }
};

/// The Ipopt options that matter; everything else stays at Ipopt's defaults.
struct IpoptSettings {
  double tol = 1e-6;                    ///< Ipopt's tol (the reference problem's)
  double acceptable_tol = 1e-6;         ///< Ipopt's default
  int acceptable_iter = 15;             ///< Ipopt's default
  /// Largest constraint violation of an acceptable point (Ipopt's acceptable_constr_viol_tol;
  /// its default 1e-2 would accept a plan off its own dynamics by a centimetre)
  double acceptable_constr_viol_tol = 1e-2;
  int max_iter = 3000;                  ///< Ipopt's default; a controller may lower it
  /// Wall-clock limit per solve, checked by the adapter after every Ipopt iteration (Ipopt
  /// 3.11's own max_cpu_time counts from the first solve of an application, so it cannot be
  /// combined with ReOptimizeTNLP); a solve stopped by it has status kTimeLimit. Below
  /// kNoWallClockLimit_s, what a solve returns depends on the machine's speed (DependsOnWallClock).
  double max_wall_time_s = kNoWallClockLimit_s;
  /// "monotone" (Ipopt's default) or "adaptive"; fixed for the life of a controller (Ipopt's
  /// ReOptimizeTNLP keeps the algorithm objects it built on the first solve).
  std::string mu_strategy = "monotone";
  double mu_init = 0.1;                 ///< Ipopt's default
  int mumps_mem_percent = 5;            ///< Ipopt's default is 1000; 5 cuts wall time 1.5-1.9x (TOOLCHAIN.md)
  /// The three below change how Ipopt gets to the solution, not the solution: the reference
  /// problem's cold solve takes the same iterations to the same optimum, with far fewer
  /// instructions per solve than with Ipopt's defaults (measured with callgrind: docs/mpc.md).
  /// UseIpoptDefaults() restores Ipopt's own values.
  int mumps_pivot_order = 0;            ///< MUMPS ordering: 0 = AMD (Ipopt's default 7 = automatic picks AMF/METIS, 13 % more work on the banded KKT)
  int min_refinement_steps = 0;         ///< iterative refinement only when the residual asks for it (Ipopt's default 1: one extra back-solve per iteration)
  double constr_mult_init_max = 0.0;    ///< 0: constraint multipliers start at 0, no least-squares estimate (Ipopt's default 1000: one extra factorisation per solve)
  int print_level = 0;                  ///< Ipopt's print_level (0 = silent; the banner is off by sb=yes)
  /// Warm starts: pass the shifted multipliers too (warm_start_init_point=yes) with these pushes.
  bool warm_start_multipliers = false;
  double warm_start_bound_push = 1e-6;
  double warm_start_bound_frac = 1e-6;
  double warm_start_mult_bound_push = 1e-6;
  /// The same pushes for Ipopt's slacks of the inequality constraints (the safety, rate and
  /// lateral-acceleration rows). Left unset, Ipopt 3.11 pushes them by its slack_bound_push
  /// (1e-2), far more than the variables, so a shifted optimum restarts away from the solution:
  /// on the NMPC benchmark's warm closed loops (docs/mpc.md) 1e-6 instead takes the iterations
  /// from 854 to 780 (reference, median 7 -> 5.5) and from 484 to 291 (default problem, median
  /// 5 -> 2).
  double warm_start_slack_bound_push = 1e-6;
  double warm_start_slack_bound_frac = 1e-6;
  double warm_start_mu_init = 1e-2;     ///< mu_init for multiplier warm starts (a tiny one fails near active constraints)
  /// Iteration budget of the primal-dual warm attempt; when it fails, the same solve retries
  /// from the shifted primal point alone with max_iter.
  int warm_start_max_iter = 10;
  /// The primal-dual attempt is left out, and the warm start is primal, when the shifted start
  /// violates the hard constraints (dynamics, bounds, rate and lateral-acceleration rows, and the
  /// keep-out rows when they are hard) by more than this: a row that the shifted plan breaks has
  /// no multiplier worth keeping, and the attempt then backtracks until its budget runs out
  /// (docs/mpc.md, "Real-time tails"). Infinity: always tried.
  double warm_start_primal_above_violation = std::numeric_limits<double>::infinity();
  /// Ipopt's mu_max (the largest barrier parameter the adaptive strategy may raise mu to) in the
  /// attempts without multipliers (primal warm and cold starts); infinity: not given, and Ipopt
  /// bounds mu by mu_max_fact (1e3) times the start's average complementarity. The closed loop
  /// caps it at mu_init: at the start of a lane change the primal start otherwise raised mu and
  /// crawled with a heavily regularised Hessian (docs/mpc.md, "The lane-change start"). The
  /// primal-dual attempts are not capped: capped, some of them ran to the iteration limit.
  double primal_mu_max = std::numeric_limits<double>::infinity();
  /// Real-time mode (off by default): a deadline on every solve and the best usable iterate at it.
  MpcRealTimeOptions real_time;
  /// Any further options, applied last (e.g. {"derivative_test", "second-order"}).
  std::vector<std::pair<std::string, std::string>> string_options;
  std::vector<std::pair<std::string, double>> numeric_options;
  std::vector<std::pair<std::string, int>> integer_options;
  void Validate(const std::string& prefix = "ipopt") const;
  /// Whether a solve's outcome (iterations, status, solution) can depend on how fast the machine
  /// runs: a wall-clock limit below kNoWallClockLimit_s, real-time mode, or Ipopt's own
  /// max_cpu_time below kNoWallClockLimit_s among the extra options. Results made with such settings are not reproducible bit for bit.
  bool DependsOnWallClock() const;
  /// Ipopt's own defaults for mumps_pivot_order, min_refinement_steps, constr_mult_init_max.
  void UseIpoptDefaults();

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("tol", s.tol);
    v("acceptable_tol", s.acceptable_tol);
    v("acceptable_iter", s.acceptable_iter);
    v("acceptable_constr_viol_tol", s.acceptable_constr_viol_tol);
    v("max_iter", s.max_iter);
    v("max_wall_time_s", s.max_wall_time_s);
    v("mu_strategy", s.mu_strategy);
    v("mu_init", s.mu_init);
    v("mumps_mem_percent", s.mumps_mem_percent);
    v("mumps_pivot_order", s.mumps_pivot_order);
    v("min_refinement_steps", s.min_refinement_steps);
    v("constr_mult_init_max", s.constr_mult_init_max);
    v("print_level", s.print_level);
    v("warm_start_multipliers", s.warm_start_multipliers);
    v("warm_start_bound_push", s.warm_start_bound_push);
    v("warm_start_bound_frac", s.warm_start_bound_frac);
    v("warm_start_mult_bound_push", s.warm_start_mult_bound_push);
    v("warm_start_slack_bound_push", s.warm_start_slack_bound_push);
    v("warm_start_slack_bound_frac", s.warm_start_slack_bound_frac);
    v("warm_start_mu_init", s.warm_start_mu_init);
    v("warm_start_max_iter", s.warm_start_max_iter);
    v("warm_start_primal_above_violation", s.warm_start_primal_above_violation);
    v("primal_mu_max", s.primal_mu_max);
    v("real_time", s.real_time);
    v("string_options", s.string_options);
    v("numeric_options", s.numeric_options);
    v("integer_options", s.integer_options);
  }
};

struct MpcSettings {
  int horizon_steps = 40;                 ///< N
  double step_s = 0.1;                    ///< dt
  int rk4_substeps = 1;                   ///< RK4 sub-steps per interval
  MpcWeights weights;
  double max_steering_rad = 0.5;          ///< |delta| bound
  double max_steering_rate_radps = kMpcInfinity;  ///< |delta_k - delta_{k-1}| <= rate dt; inf = off
  /// |a_k - a_{k-1}| <= rate dt, k = 0..N-1 with a_{-1} the applied command (a bound on the jerk
  /// of the acceleration command); inf = off.
  double max_accel_rate_mps3 = kMpcInfinity;
  double min_accel_mps2 = -6.0;           ///< a lower bound
  double max_accel_mps2 = 2.0;            ///< a upper bound
  double min_y_m = -kMpcInfinity;         ///< lower bound on the ego centre's Y (road edge + half width)
  double max_y_m = kMpcInfinity;          ///< upper bound on Y
  /// Lower bound on the speed state (v, or v_x) at stages 1..N; -inf = off. The dynamic default
  /// sets 0: without it, plans that stop behind a vehicle let Ipopt's iterates drive backwards,
  /// where the model's standstill hold makes braking ineffective (a kink the Newton steps stall on).
  double min_speed_mps = -kMpcInfinity;
  double max_lateral_accel_mps2 = kMpcInfinity;  ///< |a_y| limit at stages 1..N-1; inf = off
  VehicleGeometry ego_geometry;           ///< for the Gipps distance and the lateral clearance
  MpcSafetyOptions safety;
  IpoptSettings ipopt;
  double fallback_decel_mps2 = 4.0;       ///< braking in lane when no previous plan is left
  /// Unsolved steps in a row that may reuse the previous plan shifted by one stage before the
  /// fallback brakes in lane. The plan was made for a world that has moved on: in the
  /// emergency-braking family, 20-40 steps of a stale plan that re-accelerated ran the ego
  /// into the braking truck (docs/closed-loop.md, "Monte-Carlo results"). At most N - 1.
  int max_shifted_plan_fallbacks = 3;
  void Validate(const std::string& prefix = "mpc") const;

  /// The NMPC reference problem of NMPC-BENCHMARK.md (kinematic model, ellipses, hard).
  static MpcSettings ReferenceProblem();
  /// The reference problem as a receding-horizon controller: shifted primal-dual warm starts
  /// (the NLP is the same; the iterates on the way differ).
  static MpcSettings ReferenceClosedLoop();
  /// The toolkit's default: dynamic bicycle limits of the BMW 320i, Gipps soft constraints,
  /// steering-rate and lateral-acceleration limits, road edges of `road_min_y_m`..`road_max_y_m`.
  static MpcSettings DynamicDefault(double road_min_y_m, double road_max_y_m);

  /// Every field by name, once (safelane/core/fields.hpp): configuration files are read and
  /// written from this list.
  template <typename Visitor, typename Self>
  static void VisitFields(Visitor& v, Self& s) {
    v("horizon_steps", s.horizon_steps);
    v("step_s", s.step_s);
    v("rk4_substeps", s.rk4_substeps);
    v("weights", s.weights);
    v("max_steering_rad", s.max_steering_rad);
    v("max_steering_rate_radps", s.max_steering_rate_radps);
    v("max_accel_rate_mps3", s.max_accel_rate_mps3);
    v("min_accel_mps2", s.min_accel_mps2);
    v("max_accel_mps2", s.max_accel_mps2);
    v("min_y_m", s.min_y_m);
    v("max_y_m", s.max_y_m);
    v("min_speed_mps", s.min_speed_mps);
    v("max_lateral_accel_mps2", s.max_lateral_accel_mps2);
    v("ego_geometry", s.ego_geometry);
    v("safety", s.safety);
    v("ipopt", s.ipopt);
    v("fallback_decel_mps2", s.fallback_decel_mps2);
    v("max_shifted_plan_fallbacks", s.max_shifted_plan_fallbacks);
  }
};

/// The dynamic bicycle as the MPC's prediction model: blended to the kinematic model from 3 to
/// 10 m/s (the plant's default blend is 1 to 3 m/s). With the default step of 0.1 s and one RK4
/// sub-step, the purely dynamic model's lateral mode is beyond RK4's stability limit below
/// 7.7 m/s (rk4_stability.hpp); with this blend the amplification stays below 0.53 up to 25 m/s
/// (0.70 at 60 m/s, where the mode is slow: exp(h lambda) = 0.70).
/// The kinematic model is accurate at the low lateral accelerations of these speeds (Kong et al.,
/// IEEE IV 2015). Costs nothing per solve, unlike the three sub-steps the 1-3 m/s blend would need.
DynamicBicycleOptions MpcDynamicBicycleOptions();

enum class MpcStatus {
  kSolved,            ///< Ipopt converged to tol
  kSolvedAcceptable,  ///< Ipopt stopped at its acceptable level
  kIterationLimit,
  kTimeLimit,
  kInfeasible,        ///< locally infeasible (with soft safety: the hard constraints are)
  kNumericalError,    ///< restoration failure, step computation failure, invalid numbers, ...
  kInternalError,     ///< anything else (including an exception in a callback)
};
const char* ToString(MpcStatus s);
inline bool IsSolved(MpcStatus s) { return s == MpcStatus::kSolved || s == MpcStatus::kSolvedAcceptable; }

enum class MpcFallback {
  kNone,          ///< the returned plan is Ipopt's solution
  kShiftedPlan,   ///< the previous plan shifted by one stage (solve failed)
  kBrakeInLane,   ///< braking at fallback_decel_mps2, steering the heading back along the road (solve failed, no plan left)
  /// Real-time mode: the solve reached its deadline unconverged; the plan is the iterate with the
  /// lowest objective among those that satisfied the dynamics and hard constraints (MpcRealTimeOptions)
  kDeadlineIterate,
};
const char* ToString(MpcFallback f);

struct SolveStats {
  MpcStatus status = MpcStatus::kInternalError;
  int ipopt_status = 0;                 ///< Ipopt's ApplicationReturnStatus
  std::string ipopt_status_name;
  int iterations = 0;                   ///< summed over the attempts
  double cost = 0.0;                    ///< objective of Ipopt's final iterate (including slack penalties)
  double max_constraint_violation = 0.0;///< hard constraints and bounds, at the final iterate
  double max_safety_violation = 0.0;    ///< max over keep-out constraints of max(0, 1 - g) (g >= 1 is safe)
  double wall_time_s = 0.0;             ///< whole Solve() call
  double eval_time_s = 0.0;             ///< in function and derivative evaluations
  double solver_time_s = 0.0;           ///< wall_time_s - eval_time_s (Ipopt, MUMPS, setup)
  bool warm_started = false;             ///< the (last) attempt started from the shifted previous solution
  bool multipliers_warm_started = false; ///< ... with its multipliers
  bool reference_started = false;        ///< the (last) attempt started from MpcStart::kTrackReference's guess
  int attempts = 0;                      ///< Ipopt runs in this solve (a failed primal-dual warm start is retried)
  bool rebuilt = false;                 ///< the NLP structure was (re)built (first solve, new obstacle count)
  int obstacles_in_nlp = 0;             ///< obstacles with keep-out constraints in this solve
  int obstacles_omitted = 0;            ///< obstacles given whose constraints cannot bind (MpcSafetyOptions::omit_unreachable_obstacles)
  MpcFallback fallback = MpcFallback::kNone;
  std::string message;                  ///< what happened, in words
};

struct MpcSolution {
  SolveStats stats;
  ControlInput first_input;             ///< apply this (Ipopt's u_0, or the fallback's)
  Eigen::VectorXd times_s;              ///< t0 + k dt, k = 0..N
  Eigen::MatrixXd states;               ///< (N+1) x n_x planned states
  Eigen::MatrixXd inputs;               ///< N x 2 planned inputs [delta, a]
};

enum class MpcStart {
  kWarm,  ///< shift the previous solution by one stage when there is one (else cold)
  kCold,  ///< zero inputs, states rolled out from x_init, no multipliers
  /// Where the reference has just jumped (a lane change starts or is given up): a primal start
  /// whose steering drives the new reference (pure pursuit), with the shifted previous plan's
  /// accelerations, rolled out from x_init, when its objective is below the shifted plan's
  /// (then the shifted primal start if that attempt fails); otherwise as kWarm.
  kTrackReference,
};

class NonlinearMpc {
 public:
  /// Throws InvalidParameter ("mpc.rk4_substeps") when one RK4 sub-step of step_s / rk4_substeps
  /// is unstable for the model's decaying modes anywhere in 0-60 m/s of straight driving: use
  /// more sub-steps or MpcDynamicBicycleOptions().
  NonlinearMpc(const DynamicBicycle& model, const MpcSettings& settings);
  NonlinearMpc(const KinematicBicycle& model, const MpcSettings& settings);
  ~NonlinearMpc();
  NonlinearMpc(const NonlinearMpc&) = delete;
  NonlinearMpc& operator=(const NonlinearMpc&) = delete;

  /// Plans from state x_init (the model's state vector) at time t0_s, with u_prev the input
  /// applied before t0, tracking `reference` and keeping clear of `obstacles` (predicted
  /// tracks, sampled at t0 + k dt). Never throws for a solver outcome: see stats.status and
  /// stats.fallback. Throws InvalidParameter on a wrong state size or non-finite input.
  MpcSolution Solve(double t0_s, const Eigen::VectorXd& x_init, const ControlInput& u_prev,
                    const MpcReference& reference, const std::vector<VehicleTrack>& obstacles,
                    MpcStart start = MpcStart::kWarm);

  /// Forgets the previous solution (the next warm solve is cold).
  void Reset();
  /// Moves the bounds on the ego centre's Y for the next solves (a decision layer confining the
  /// car to its lane, or to source and target lane during a change); the warm start is kept.
  /// Throws InvalidParameter ("mpc.min_y_m") unless min_y_m < max_y_m (infinities allowed).
  void SetLateralBounds(double min_y_m, double max_y_m);
  const MpcSettings& settings() const;
  int state_dimension() const;
  /// Model state vector from a VehicleState (kinematic: speed = |v|; dynamic: v_x, v_y, r).
  Eigen::VectorXd StateVector(const VehicleState& s) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace safelane
