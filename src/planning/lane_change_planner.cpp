#include "safelane/planning/lane_change_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <sstream>

#include "planning/lane_change_problem.hpp"
#include "safelane/core/error.hpp"

namespace safelane {

using planning_internal::Ad2;
using planning_internal::LaneChangeProblem;
using planning_internal::ObstacleTerm;
using planning_internal::ProblemData;

const char* ToString(LaneChangeAlgorithm a) {
  switch (a) {
    case LaneChangeAlgorithm::kGradientSlsqp: return "LD_SLSQP";
    case LaneChangeAlgorithm::kDerivativeFreeCobyla: return "LN_COBYLA";
  }
  return "unknown";
}

const char* ToString(LaneChangePlanStatus s) {
  switch (s) {
    case LaneChangePlanStatus::kOptimal: return "optimal";
    case LaneChangePlanStatus::kFeasibleNotOptimal: return "feasible_not_optimal";
    case LaneChangePlanStatus::kGapRejected: return "gap_rejected";
    case LaneChangePlanStatus::kInvalidRequest: return "invalid_request";
  }
  return "unknown";
}

void LaneChangeCostWeights::Validate(const std::string& prefix) const {
  detail::RequireNonNegative(lateral_accel_s3pm2, prefix + ".lateral_accel_s3pm2");
  detail::RequireNonNegative(lateral_jerk_s5pm2, prefix + ".lateral_jerk_s5pm2");
  detail::RequireNonNegative(time_1ps, prefix + ".time_1ps");
  detail::RequireNonNegative(distance_1pm, prefix + ".distance_1pm");
  if (lateral_accel_s3pm2 + lateral_jerk_s5pm2 <= 0.0)
    throw InvalidParameter(prefix + ".lateral_accel_s3pm2", "a comfort weight must be > 0 (else the shortest change always wins)");
}

void LaneChangePlannerParameters::Validate(const std::string& prefix) const {
  weights.Validate(prefix + ".weights");
  detail::RequirePositive(max_lateral_accel_mps2, prefix + ".max_lateral_accel_mps2");
  detail::RequirePositive(min_duration_s, prefix + ".min_duration_s");
  detail::RequireFinite(max_duration_s, prefix + ".max_duration_s");
  if (!(max_duration_s > min_duration_s)) throw InvalidParameter(prefix + ".max_duration_s", "must be > min_duration_s");
  detail::RequireNonNegative(max_start_delay_s, prefix + ".max_start_delay_s");
  detail::RequireNonNegative(safety_buffer_m, prefix + ".safety_buffer_m");
  if (constraint_samples < 2) throw InvalidParameter(prefix + ".constraint_samples", "must be >= 2");
  if (grid_durations < 2) throw InvalidParameter(prefix + ".grid_durations", "must be >= 2");
  if (grid_delays < 1) throw InvalidParameter(prefix + ".grid_delays", "must be >= 1");
  detail::RequirePositive(relevance_range_m, prefix + ".relevance_range_m");
  detail::RequirePositive(xtol_rel, prefix + ".xtol_rel");
  if (max_evaluations < 1) throw InvalidParameter(prefix + ".max_evaluations", "must be >= 1");
  detail::RequirePositive(verification_step_s, prefix + ".verification_step_s");
}

namespace planning_internal {

double LaneChangeProblem::Cost(const double* z, double* grad) const {
  if (grad == nullptr) return Evaluate<double>(z[0], z[1], nullptr);
  const Ad2 cost = Evaluate<Ad2>(Ad2(z[0], 2, 0), Ad2(z[1], 2, 1), nullptr);
  grad[0] = cost.derivatives()(0);
  grad[1] = cost.derivatives()(1);
  return cost.value();
}

void LaneChangeProblem::Constraints(const double* z, double* c, double* jac) const {
  const int m = constraint_count();
  if (jac == nullptr) {
    Evaluate<double>(z[0], z[1], c);
    return;
  }
  std::vector<Ad2> ca(static_cast<std::size_t>(m));
  Evaluate<Ad2>(Ad2(z[0], 2, 0), Ad2(z[1], 2, 1), ca.data());
  for (int i = 0; i < m; ++i) {
    c[i] = ca[i].value();
    jac[2 * i] = ca[i].derivatives()(0);
    jac[2 * i + 1] = ca[i].derivatives()(1);
  }
}

double LaneChangeProblem::MaxConstraint(double duration, double delay) const {
  std::vector<double> c(static_cast<std::size_t>(constraint_count()));
  Evaluate<double>(duration, delay, c.data());
  return *std::max_element(c.begin(), c.end());
}

}  // namespace planning_internal

namespace {

// NLopt sees 1 variable (T) when no delay is allowed, else 2 (T, t_d).
struct Callback {
  const LaneChangeProblem* problem = nullptr;
  bool with_delay = true;
  int evaluations = 0;
  bool failed = false;
  std::string error;
  std::vector<double> jac;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* cb = static_cast<Callback*>(data);
  try {
    ++cb->evaluations;
    const double z[2] = {x[0], n > 1 ? x[1] : 0.0};
    double g[2];
    const double f = cb->problem->Cost(z, grad ? g : nullptr);
    if (grad) {
      grad[0] = g[0];
      if (n > 1) grad[1] = g[1];
    }
    return f;
  } catch (const std::exception& e) {
    cb->failed = true;
    cb->error = e.what();
    return std::numeric_limits<double>::max();
  }
}

void ConstraintVector(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  auto* cb = static_cast<Callback*>(data);
  try {
    const double z[2] = {x[0], n > 1 ? x[1] : 0.0};
    if (grad == nullptr) {
      cb->problem->Constraints(z, result, nullptr);
      return;
    }
    cb->jac.resize(2 * static_cast<std::size_t>(m));
    cb->problem->Constraints(z, result, cb->jac.data());
    for (unsigned i = 0; i < m; ++i)
      for (unsigned j = 0; j < n; ++j) grad[i * n + j] = cb->jac[2 * i + j];
  } catch (const std::exception& e) {
    cb->failed = true;
    cb->error = e.what();
    for (unsigned i = 0; i < m; ++i) result[i] = std::numeric_limits<double>::max();
  }
}

std::vector<double> Linspace(double lo, double hi, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = n == 1 ? lo : lo + (hi - lo) * i / (n - 1);
  return v;
}

// Feasibility tolerance on the scaled constraints (m for safety rows, relative for comfort rows):
// SLSQP and COBYLA stop within about 1e-8 of an active constraint; 1e-6 accepts that, and the
// dense check afterwards (with no buffer) is what guarantees safety.
constexpr double kFeasibilityTolerance = 1e-6;

// Lowest ego speed the plan may reach: below it x_f -> 0 and the cubic degenerates.
constexpr double kMinSpeed_mps = 1.0;

// The request's values: non-finite or out-of-range ones are caller errors (InvalidParameter).
void ValidateRequestValues(const LaneChangeRequest& req) {
  req.ego_geometry.Validate("request.ego_geometry");
  detail::RequireFinite(req.ego.t_s, "request.ego.t_s");
  detail::RequireFinite(req.ego.x_m, "request.ego.x_m");
  detail::RequireFinite(req.ego.y_m, "request.ego.y_m");
  detail::RequireInRange(req.ego.heading_rad, -1.4, 1.4, "request.ego.heading_rad");
  detail::RequireNonNegative(req.ego.speed_mps, "request.ego.speed_mps");
  detail::RequireFinite(req.planned_accel_mps2, "request.planned_accel_mps2");
}

// Why the planner cannot plan this request (kInvalidRequest), or empty when it can.
std::string WhyUnplannable(const LaneChangeRequest& req, const LaneChangePlannerParameters& params, const Highway& highway) {
  if (req.target_lane < 1 || req.target_lane > highway.lane_count() || req.source_lane < 1 ||
      req.source_lane > highway.lane_count())
    return "source or target lane is not a lane of the highway";
  const double horizon_s = params.max_start_delay_s + params.max_duration_s;
  if (req.ego.speed_mps < kMinSpeed_mps || req.ego.speed_mps + std::min(0.0, req.planned_accel_mps2) * horizon_s < kMinSpeed_mps)
    return "the ego's speed falls below 1 m/s inside the search window";
  return {};
}

// The obstacles of the problem by role: the nearest vehicle ahead in the source lane at t0, and
// every vehicle whose centre is in the target lane at t0 or at any predicted sample inside the
// search window (so a vehicle predicted to cut into the target lane counts, and may be both).
// The plan records the target lane's lead and lag and the source lane's leader.
void AssignObstacleRoles(const LaneChangeRequest& req, const std::vector<VehicleTrack>& predicted,
                         const LaneChangePlannerParameters& params, const Highway& highway, ProblemData& data,
                         LaneChangePlan& plan) {
  const double horizon_s = params.max_start_delay_s + params.max_duration_s;
  double lead_dx = std::numeric_limits<double>::infinity(), lag_dx = -std::numeric_limits<double>::infinity();
  double leader_dx = std::numeric_limits<double>::infinity();
  const VehicleTrack* leader = nullptr;
  for (const VehicleTrack& o : predicted) {
    if (o.trajectory.empty()) continue;
    const TrajectoryPoint p = o.trajectory.Sample(req.ego.t_s);
    const double dx = p.x_m - req.ego.x_m;
    if (std::abs(dx) > params.relevance_range_m) continue;
    const int lane = highway.LaneAt(p.y_m);
    bool in_target = lane == req.target_lane;
    for (const TrajectoryPoint& q : o.trajectory.points()) {
      if (in_target) break;
      if (q.t_s > req.ego.t_s && q.t_s <= req.ego.t_s + horizon_s) in_target = highway.LaneAt(q.y_m) == req.target_lane;
    }
    if (in_target) {
      data.obstacles.push_back({&o, false});
      if (dx >= 0.0 && dx < lead_dx) {
        lead_dx = dx;
        plan.target_lead_id = o.id;
      } else if (dx < 0.0 && dx > lag_dx) {
        lag_dx = dx;
        plan.target_lag_id = o.id;
      }
    }
    if (lane == req.source_lane && lane != req.target_lane && dx > 0.0 && dx < leader_dx) {
      leader_dx = dx;
      leader = &o;
    }
  }
  if (leader != nullptr) {
    data.obstacles.push_back({leader, true});
    plan.current_lane_leader_id = leader->id;
  }
}

// The best safe point of the (start delay, duration) grid, or evidence that there is none.
struct GridSearch {
  double cost = std::numeric_limits<double>::infinity();
  double duration_s = 0.0, delay_s = 0.0;
  double least_violation = std::numeric_limits<double>::infinity();
  bool found() const { return std::isfinite(cost); }
};

GridSearch SearchGrid(const LaneChangeProblem& problem, const LaneChangePlannerParameters& params, bool with_delay) {
  GridSearch g;
  for (double d : Linspace(0.0, params.max_start_delay_s, with_delay ? params.grid_delays : 1))
    for (double T : Linspace(params.min_duration_s, params.max_duration_s, params.grid_durations)) {
      const double v = problem.MaxConstraint(T, d);
      g.least_violation = std::min(g.least_violation, v);
      if (v > 0.0) continue;
      const double c = problem.Evaluate<double>(T, d, nullptr);
      if (c < g.cost) {
        g.cost = c;
        g.duration_s = T;
        g.delay_s = d;
      }
    }
  return g;
}

// NLopt's refinement of the grid point: its point when feasible and no worse, else the grid's.
struct Refinement {
  double duration_s = 0.0, delay_s = 0.0, cost = 0.0;
  bool converged = false;
  int evaluations = 0;
  std::string message;  ///< why not converged ("" when it did)
};

Refinement RefineWithNlopt(const LaneChangeProblem& problem, const LaneChangePlannerParameters& params, bool with_delay,
                           const GridSearch& grid) {
  const unsigned n = with_delay ? 2 : 1;
  nlopt::opt opt(params.algorithm == LaneChangeAlgorithm::kGradientSlsqp ? nlopt::LD_SLSQP : nlopt::LN_COBYLA, n);
  std::vector<double> lb{params.min_duration_s}, ub{params.max_duration_s}, x{grid.duration_s};
  std::vector<double> step{0.1 * (params.max_duration_s - params.min_duration_s)};
  if (with_delay) {
    lb.push_back(0.0);
    ub.push_back(params.max_start_delay_s);
    x.push_back(grid.delay_s);
    step.push_back(0.1 * params.max_start_delay_s);
  }
  Callback cb;
  cb.problem = &problem;
  cb.with_delay = with_delay;
  Refinement r;
  r.duration_s = grid.duration_s;
  r.delay_s = grid.delay_s;
  r.cost = grid.cost;
  try {
    opt.set_lower_bounds(lb);
    opt.set_upper_bounds(ub);
    opt.set_min_objective(Objective, &cb);
    opt.add_inequality_mconstraint(ConstraintVector, &cb,
                                   std::vector<double>(static_cast<std::size_t>(problem.constraint_count()), 1e-9));
    opt.set_xtol_rel(params.xtol_rel);
    opt.set_ftol_rel(1e-14);
    opt.set_maxeval(params.max_evaluations);
    if (params.algorithm == LaneChangeAlgorithm::kDerivativeFreeCobyla) opt.set_initial_step(step);
    double f = 0.0;
    const nlopt::result result = opt.optimize(x, f);
    r.converged = result == nlopt::SUCCESS || result == nlopt::FTOL_REACHED || result == nlopt::XTOL_REACHED;
    if (!r.converged) r.message = "NLopt stopped with result " + std::to_string(static_cast<int>(result));
  } catch (const std::exception& e) {
    // roundoff_limited, forced_stop, ...: NLopt leaves its last point in x, judged below.
    r.message = std::string("NLopt: ") + e.what();
  }
  r.evaluations = cb.evaluations;
  if (cb.failed) {
    r.message = "evaluation failed: " + cb.error;
    r.converged = false;
    return r;
  }
  // Take NLopt's point if it is feasible and no worse than the grid point, whatever the result code.
  const double T = x[0], d = with_delay ? x[1] : 0.0;
  const bool inside =
      std::isfinite(T) && std::isfinite(d) && T >= lb[0] && T <= ub[0] && d >= 0.0 && d <= params.max_start_delay_s;
  const double f = inside ? problem.Evaluate<double>(T, d, nullptr) : std::numeric_limits<double>::infinity();
  if (inside && problem.MaxConstraint(T, d) <= kFeasibilityTolerance && f <= grid.cost + 1e-12 * std::abs(grid.cost)) {
    r.duration_s = T;
    r.delay_s = d;
    r.cost = f;
  } else {
    r.converged = false;
  }
  return r;
}

// The dense check of the plan without buffer: its peak lateral acceleration and its smallest
// safety margin (with the vehicle that sets it), each window sampled from its own start:
// [t0, te] for the current-lane leader, [ts, te] else.
void CheckDensely(const LaneChangeProblem& problem, const ProblemData& data, const LaneChangeReference& ref,
                  double verification_step_s, LaneChangePlan& plan) {
  const double z_d = plan.start_delay_s, z_T = plan.duration_s;
  plan.min_safety_margin_m = std::numeric_limits<double>::infinity();
  auto dense = [&](double tau0, const std::function<void(double)>& visit) {
    const double span = z_d + z_T - tau0;
    const int steps = std::max(1, static_cast<int>(std::ceil(span / verification_step_s)));
    for (int i = 0; i <= steps; ++i) visit(tau0 + span * i / steps);
  };
  dense(z_d, [&](double tau) {
    plan.peak_lateral_accel_mps2 =
        std::max(plan.peak_lateral_accel_mps2, std::abs(ref.Sample(data.t0_s + tau).lateral_accel_mps2));
  });
  for (const ObstacleTerm& o : data.obstacles) {
    dense(o.current_lane_leader ? 0.0 : z_d, [&](double tau) {
      const double margin = -problem.SafetyRow<double>(o, tau, 0.0);
      if (margin < plan.min_safety_margin_m) {
        plan.min_safety_margin_m = margin;
        plan.critical_obstacle_id = o.track->id;
      }
    });
  }
}

}  // namespace

LaneChangePlanner::LaneChangePlanner(const LaneChangePlannerParameters& params,
                                     std::shared_ptr<const SafeDistanceModel> model, const Highway& highway)
    : params_(params), model_(std::move(model)), highway_(highway) {
  params_.Validate();
  if (!model_) throw InvalidParameter("planner.model", "must not be null");
}

// Phases: the request checked, the obstacles assigned their roles, a grid search for a safe
// (delay, duration), NLopt's refinement of it, the cubic built and checked densely.
LaneChangePlan LaneChangePlanner::Plan(const LaneChangeRequest& req, const std::vector<VehicleTrack>& predicted) const {
  const auto wall_start = std::chrono::steady_clock::now();
  LaneChangePlan plan;
  plan.algorithm = ToString(params_.algorithm);
  auto finish = [&](LaneChangePlanStatus status, std::string message) -> LaneChangePlan& {
    plan.status = status;
    plan.message = std::move(message);
    plan.solve_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    return plan;
  };
  ValidateRequestValues(req);
  if (std::string why = WhyUnplannable(req, params_, highway_); !why.empty())
    return finish(LaneChangePlanStatus::kInvalidRequest, std::move(why));

  ProblemData data;
  data.t0_s = req.ego.t_s;
  data.x0_m = req.ego.x_m;
  data.y0_m = req.ego.y_m;
  data.tan_theta = std::tan(req.ego.heading_rad);
  data.v0_mps = req.ego.speed_mps;
  data.accel_mps2 = req.planned_accel_mps2;
  data.target_y_m = highway_.LaneCenterY(req.target_lane);
  data.ego_length_m = req.ego_geometry.length_m;
  data.model = model_.get();
  data.params = params_;
  AssignObstacleRoles(req, predicted, params_, highway_, data, plan);
  const LaneChangeProblem problem(data);
  const bool with_delay = params_.max_start_delay_s > 0.0;

  const GridSearch grid = SearchGrid(problem, params_, with_delay);
  if (!grid.found()) {
    std::ostringstream os;
    os << "no safe lane change with duration in [" << params_.min_duration_s << ", " << params_.max_duration_s
       << "] s and start delay in [0, " << params_.max_start_delay_s << "] s (least constraint violation "
       << grid.least_violation << ")";
    return finish(LaneChangePlanStatus::kGapRejected, os.str());
  }
  const Refinement r = RefineWithNlopt(problem, params_, with_delay, grid);
  plan.evaluations = r.evaluations;

  const double z_T = r.duration_s, z_d = r.delay_s;
  const double xs = problem.X(z_d), xf = problem.X(z_d + z_T) - xs;
  const double ys = data.y0_m + data.tan_theta * xs;
  const CubicLaneChangePath path(req.ego.heading_rad, xf, data.target_y_m - ys);
  LaneChangeReference ref(data.t0_s, data.x0_m, data.y0_m, data.v0_mps, data.accel_mps2, data.t0_s + z_d, path);
  plan.start_delay_s = z_d;
  plan.duration_s = z_T;
  plan.length_m = xf;
  plan.lateral_offset_m = path.lateral_offset_m();
  plan.start_time_s = data.t0_s + z_d;
  plan.end_time_s = data.t0_s + z_d + z_T;
  plan.cost = r.cost;
  CheckDensely(problem, data, ref, params_.verification_step_s, plan);
  // The comfort rows hold at the check points; between them y_tt may exceed a_y,max by rounding only.
  constexpr double kComfortSlack = 1e-6;
  if (plan.min_safety_margin_m < 0.0 ||
      plan.peak_lateral_accel_mps2 > params_.max_lateral_accel_mps2 * (1.0 + kComfortSlack)) {
    std::ostringstream os;
    os << "the best plan found violates " << (plan.min_safety_margin_m < 0.0 ? "safety" : "comfort")
       << " between check points (margin " << plan.min_safety_margin_m << " m, peak lateral acceleration "
       << plan.peak_lateral_accel_mps2 << " m/s^2): increase constraint_samples or safety_buffer_m";
    return finish(LaneChangePlanStatus::kGapRejected, os.str());
  }
  plan.reference.emplace(ref);
  return finish(r.converged ? LaneChangePlanStatus::kOptimal : LaneChangePlanStatus::kFeasibleNotOptimal,
                r.converged && r.message.empty() ? std::string("converged") : r.message);
}
}  // namespace safelane
