// NonlinearMpc: the Ipopt application around MpcProblem (docs/mpc.md).
#include "safelane/control/mpc.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <new>
#include <sstream>
#include <thread>

#include "control/ipopt_clock.hpp"
#include "control/ipopt_lock.hpp"
#include "control/mpc_problem.hpp"
#include "control/mpc_tnlp.hpp"
#include "safelane/core/error.hpp"
#include "safelane/dynamics/rk4_stability.hpp"

namespace safelane {

namespace control_internal {

/// The process-wide Ipopt lock: held by every NonlinearMpc from before it creates its
/// IpoptApplication until after it destroys it (Ipopt/MUMPS keep global state; a mutex
/// around each solve is not enough, TOOLCHAIN.md). Recursive, so one thread may own several
/// controllers; other threads block until that thread has destroyed all of them.
std::recursive_mutex& IpoptProcessMutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

void ResetIpoptProcessMutexInForkedChild() {
  // The parent's holders (its controllers, on whatever thread) do not exist in the child: the
  // copy of a held mutex would block the child's first controller forever.
  std::recursive_mutex& mutex = IpoptProcessMutex();
  new (&mutex) std::recursive_mutex();
}

const char* IpoptStatusName(int s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
    default: return "unknown";
  }
}

MpcStatus MapIpoptStatus(int s) {
  switch (s) {
    case Ipopt::Solve_Succeeded: return MpcStatus::kSolved;
    case Ipopt::Solved_To_Acceptable_Level: return MpcStatus::kSolvedAcceptable;
    case Ipopt::Maximum_Iterations_Exceeded: return MpcStatus::kIterationLimit;
    case Ipopt::Maximum_CpuTime_Exceeded: return MpcStatus::kTimeLimit;
    case Ipopt::Infeasible_Problem_Detected: return MpcStatus::kInfeasible;
    case Ipopt::Search_Direction_Becomes_Too_Small:
    case Ipopt::Diverging_Iterates:
    case Ipopt::Restoration_Failed:
    case Ipopt::Error_In_Step_Computation:
    case Ipopt::Invalid_Number_Detected:
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return MpcStatus::kNumericalError;
    default: return MpcStatus::kInternalError;
  }
}

void SetString(Ipopt::IpoptApplication& app, const std::string& name, const std::string& value) {
  if (!app.Options()->SetStringValue(name, value))
    throw InvalidParameter("ipopt." + name, "Ipopt rejected the value '" + value + "'");
}
void SetNumeric(Ipopt::IpoptApplication& app, const std::string& name, double value) {
  if (!app.Options()->SetNumericValue(name, value))
    throw InvalidParameter("ipopt." + name, "Ipopt rejected the value " + std::to_string(value));
}
void SetInteger(Ipopt::IpoptApplication& app, const std::string& name, int value) {
  if (!app.Options()->SetIntegerValue(name, value))
    throw InvalidParameter("ipopt." + name, "Ipopt rejected the value " + std::to_string(value));
}

}  // namespace control_internal

using namespace control_internal;

struct NonlinearMpc::Impl {
  virtual ~Impl() = default;
  virtual MpcSolution Solve(double t0_s, const Eigen::VectorXd& x_init, const ControlInput& u_prev,
                            const MpcReference& reference, const std::vector<VehicleTrack>& obstacles,
                            MpcStart start) = 0;
  virtual void Reset() = 0;
  virtual void SetLateralBounds(double min_y_m, double max_y_m) = 0;
  virtual int nx() const = 0;
  virtual Eigen::VectorXd StateVector(const VehicleState& s) const = 0;
  MpcSettings settings;
};

namespace {

template <typename Model>
class MpcCore final : public NonlinearMpc::Impl {
 public:
  using Problem = MpcProblem<Model>;
  using Tnlp = MpcTnlp<Model>;
  static constexpr int kNx = Model::kStates;

  MpcCore(const Model& model, const MpcSettings& s) : lock_(IpoptProcessMutex()), model_(model) {
    settings = s;
    owner_ = std::this_thread::get_id();
    app_ = new Ipopt::IpoptApplication();
    ApplyOptions();
    Ipopt::IpoptApplication& app = *app_;
    if (app.Initialize("") != Ipopt::Solve_Succeeded)
      throw InvalidParameter("ipopt", "IpoptApplication::Initialize failed");
  }

  ~MpcCore() override {
    // The Ipopt objects go first, while the lock is still held.
    tnlp_ = nullptr;
    app_ = nullptr;
  }

  /// The options every attempt starts from (MpcCore's constructor, and again after
  /// SetMuCap).
  void ApplyOptions() {
    Ipopt::IpoptApplication& app = *app_;
    const IpoptSettings& o = settings.ipopt;
    SetString(app, "sb", "yes");
    SetInteger(app, "print_level", o.print_level);
    SetString(app, "linear_solver", "mumps");
    SetString(app, "hessian_approximation", "exact");
    SetNumeric(app, "tol", o.tol);
    SetNumeric(app, "acceptable_tol", o.acceptable_tol);
    SetInteger(app, "acceptable_iter", o.acceptable_iter);
    SetNumeric(app, "acceptable_constr_viol_tol", o.acceptable_constr_viol_tol);
    SetInteger(app, "max_iter", o.max_iter);
    SetString(app, "mu_strategy", o.mu_strategy);
    SetInteger(app, "mumps_mem_percent", o.mumps_mem_percent);
    SetInteger(app, "mumps_pivot_order", o.mumps_pivot_order);
    SetInteger(app, "min_refinement_steps", o.min_refinement_steps);
    SetNumeric(app, "constr_mult_init_max", o.constr_mult_init_max);
    for (const auto& [k, v] : o.string_options) SetString(app, k, v);
    for (const auto& [k, v] : o.numeric_options) SetNumeric(app, k, v);
    for (const auto& [k, v] : o.integer_options) SetInteger(app, k, v);
  }

  /// IpoptSettings::primal_mu_max for an attempt: Ipopt's mu_max, once given, replaces its own
  /// bound (mu_max_fact times the start's average complementarity) and an option cannot be
  /// unset, so an attempt without the cap after one with it gets the options anew.
  void SetMuCap(bool cap) {
    if (cap == mu_capped_) return;
    if (cap) {
      SetNumeric(*app_, "mu_max", settings.ipopt.primal_mu_max);
    } else {
      app_->Options()->clear();
      ApplyOptions();
    }
    mu_capped_ = cap;
  }

  int nx() const override { return kNx; }
  Eigen::VectorXd StateVector(const VehicleState& s) const override {
    return MpcModelTraits<Model>::StateVector(s);
  }
  void Reset() override {
    has_prev_ = false;
    has_multipliers_ = false;
    has_plan_ = false;
    fallback_shifts_ = 0;
  }
  void SetLateralBounds(double min_y_m, double max_y_m) override {
    settings.min_y_m = min_y_m;
    settings.max_y_m = max_y_m;
    if (problem_) problem_->SetLateralBounds(min_y_m, max_y_m);  // read again by every solve's get_bounds_info
  }

  MpcSolution Solve(double t0_s, const Eigen::VectorXd& x_init, const ControlInput& u_prev,
                    const MpcReference& reference, const std::vector<VehicleTrack>& obstacles,
                    MpcStart start) override {
    const auto wall0 = std::chrono::steady_clock::now();
    CheckArguments(x_init, u_prev);
    MpcSolution sol;
    SolveStats& st = sol.stats;
    std::vector<VehicleTrack> kept;  // filled only when some obstacles are left out
    const std::vector<VehicleTrack>& in_nlp = ObstaclesThatCanBind(t0_s, x_init, obstacles, kept, st);
    PrepareProblem(in_nlp, st);
    typename Problem::State x0 = x_init;
    problem_->SetData(t0_s, x0, u_prev, reference, in_nlp);

    std::ostringstream msg;
    const Ipopt::ApplicationReturnStatus ret = RunAttempts(Attempts(start, msg), wall0, st, msg);
    RecordOutcome(ret, st);
    const std::vector<double> plan = ChoosePlan(st, msg);
    FillSolution(t0_s, plan, sol);
    st.message = msg.str();
    st.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    st.solver_time_s = st.wall_time_s - st.eval_time_s;
    return sol;
  }

 private:
  /// One Ipopt run of a solve: from the shifted previous solution (with its multipliers or
  /// without) or from the cold start.
  struct Attempt {
    bool warm, mult;
    bool track = false;  ///< MpcStart::kTrackReference's guess (primal)
  };

  void CheckArguments(const Eigen::VectorXd& x_init, const ControlInput& u_prev) const {
    if (std::this_thread::get_id() != owner_)
      throw std::logic_error("NonlinearMpc::Solve: called from a thread other than the one that created it "
                             "(Ipopt is not thread-safe; run parallel work in processes)");
    if (x_init.size() != kNx) throw InvalidParameter("mpc.x_init", "expected " + std::to_string(kNx) + " states");
    for (int i = 0; i < kNx; ++i) detail::RequireFinite(x_init(i), "mpc.x_init[" + std::to_string(i) + "]");
    detail::RequireFinite(u_prev.steering_rad, "mpc.u_prev.steering_rad");
    detail::RequireFinite(u_prev.accel_mps2, "mpc.u_prev.accel_mps2");
  }

  /// The obstacles whose constraints can bind (MpcSafetyOptions::omit_unreachable_obstacles):
  /// `obstacles` itself, or the subset copied into `kept` when some are left out.
  const std::vector<VehicleTrack>& ObstaclesThatCanBind(double t0_s, const Eigen::VectorXd& x_init,
                                                         const std::vector<VehicleTrack>& obstacles,
                                                         std::vector<VehicleTrack>& kept, SolveStats& st) const {
    const MpcSettings& s = settings;
    const std::vector<VehicleTrack>* in_nlp = &obstacles;
    if (s.safety.omit_unreachable_obstacles) {
      const auto [min_y, max_y] = MpcYBounds(s, x_init(1));
      std::vector<bool> binds(obstacles.size());
      for (std::size_t i = 0; i < obstacles.size(); ++i) binds[i] = KeepOutCanBind(s, t0_s, min_y, max_y, obstacles[i]);
      if (std::find(binds.begin(), binds.end(), false) != binds.end()) {
        for (std::size_t i = 0; i < obstacles.size(); ++i)
          if (binds[i]) kept.push_back(obstacles[i]);
        in_nlp = &kept;
      }
    }
    st.obstacles_in_nlp = static_cast<int>(in_nlp->size());
    st.obstacles_omitted = static_cast<int>(obstacles.size() - in_nlp->size());
    return *in_nlp;
  }

  /// (Re)builds the NLP for a new obstacle count; drops the multipliers when the obstacles
  /// (their ids, in order) changed, unless some were only left out.
  void PrepareProblem(const std::vector<VehicleTrack>& in_nlp, SolveStats& st) {
    std::vector<int> ids;
    for (const VehicleTrack& tr : in_nlp) ids.push_back(tr.id);
    const bool rebuild = !problem_ || problem_->n_obstacles() != static_cast<int>(in_nlp.size());
    if (rebuild) {
      problem_ = std::make_shared<Problem>(model_, settings, static_cast<int>(in_nlp.size()));
      tnlp_ = new Tnlp(problem_);
      reoptimize_ok_ = false;
    }
    // Multipliers carry over to the same obstacles in the same order (the slack and keep-out
    // rows are per obstacle), and to what is left when some of them leave the NLP (the
    // remaining rows' multipliers are moved to their new places); not to a new obstacle, whose
    // rows would start from nothing beside warm ones (tried: more iterations, docs/mpc.md). The
    // primal start needs only the states and inputs.
    if (ids != prev_ids_) {
      const std::vector<int> from = control_internal::KeptObstacles(prev_ids_, ids);
      if (has_multipliers_ && from.size() == ids.size())
        KeepMultipliersOf(from, static_cast<int>(prev_ids_.size()));
      else
        has_multipliers_ = false;
    }
    prev_ids_ = std::move(ids);
    st.rebuilt = rebuild;
  }

  /// Moves the previous solution's slack-bound and keep-out-row multipliers of the obstacles
  /// kept (`from`: their places among the `before` obstacles) to the new NLP's layout; the
  /// states', inputs' and other rows' entries do not depend on the obstacles.
  void KeepMultipliersOf(const std::vector<int>& from, int before) {
    const Problem& p = *problem_;
    const auto remap = [&](std::vector<double>& v, int block_start) {
      v = control_internal::KeepObstacleEntries(v, block_start, p.horizon(), before, from);
    };
    if (p.soft()) {
      remap(prev_zl_, p.n_base());
      remap(prev_zu_, p.n_base());
    }
    remap(prev_lambda_, p.row_safety());
  }

  /// With a previous solution, first the shifted primal-dual point (if enabled; a limited
  /// number of iterations, since near newly active constraints it can wander off), then the
  /// shifted primal point alone; otherwise (or when asked) the cold start. ShiftedStart reads
  /// only the states and inputs of the previous solution (their layout does not depend on the
  /// obstacles) and sets the slacks from the new constraints.
  std::vector<Attempt> Attempts(MpcStart start, std::ostringstream& msg) {
    std::vector<Attempt> attempts;
    const bool have_prev = has_prev_ && static_cast<int>(prev_.size()) >= problem_->n_base();
    if (start == MpcStart::kTrackReference && TrackingStartIsBetter(have_prev)) {
      attempts.push_back({have_prev, false, true});
      if (have_prev) attempts.push_back({true, false});
      return attempts;
    }
    const bool can_warm = start != MpcStart::kCold && have_prev;
    bool primal_dual = can_warm && settings.ipopt.warm_start_multipliers && has_multipliers_;
    const double max_start_violation = settings.ipopt.warm_start_primal_above_violation;
    if (primal_dual && max_start_violation < kMpcInfinity) {
      // IpoptSettings::warm_start_primal_above_violation
      std::vector<double> w(problem_->n());
      problem_->ShiftedStart(prev_.data(), w.data());
      const double violation = problem_->MaxHardViolation(w.data());
      if (violation > max_start_violation) {
        primal_dual = false;
        msg << "shifted start off the hard constraints by " << violation << ": no primal-dual attempt; ";
      }
    }
    if (primal_dual) attempts.push_back({true, true});
    if (can_warm) attempts.push_back({true, false});
    if (!can_warm) attempts.push_back({false, false});
    return attempts;
  }

  /// MpcStart::kTrackReference: of the reference-tracking guess and the shifted plan, the one
  /// with the lower objective (the slack penalties of the keep-out rows it violates included)
  /// is the start; driving the new reference at once can run into vehicles the old plan kept
  /// clear of (docs/mpc.md, "The lane-change start").
  bool TrackingStartIsBetter(bool have_prev) const {
    if (!have_prev) return true;
    const Problem& p = *problem_;
    std::vector<double> tracking(p.n()), shifted(p.n());
    p.TrackingStart(prev_.data(), tracking.data());
    p.ShiftedStart(prev_.data(), shifted.data());
    return p.Objective(tracking.data()) < p.Objective(shifted.data());
  }

  /// The starting point of an attempt and the options that differ between attempts.
  void PrepareAttempt(const Attempt& at) {
    const MpcSettings& s = settings;
    Problem& p = *problem_;
    Tnlp& tnlp = *tnlp_;
    if (at.track)
      p.TrackingStart(at.warm ? prev_.data() : nullptr, tnlp.x0.data());
    else if (at.warm)
      p.ShiftedStart(prev_.data(), tnlp.x0.data());
    else
      p.ColdStart(tnlp.x0.data());
    tnlp.init_multipliers = at.mult;
    if (at.mult) {
      p.ShiftVariableVector(prev_zl_.data(), tnlp.z_l0.data());
      p.ShiftVariableVector(prev_zu_.data(), tnlp.z_u0.data());
      p.ShiftConstraintVector(prev_lambda_.data(), tnlp.lambda0.data());
    }
    SetMuCap(!at.mult && std::isfinite(s.ipopt.primal_mu_max));
    if (s.ipopt.warm_start_multipliers) {
      // Options that differ between the attempts, set every time.
      Ipopt::IpoptApplication& app = *app_;
      SetString(app, "warm_start_init_point", at.mult ? "yes" : "no");
      SetNumeric(app, "mu_init", at.mult ? s.ipopt.warm_start_mu_init : s.ipopt.mu_init);
      SetInteger(app, "max_iter", at.mult ? std::min(s.ipopt.max_iter, s.ipopt.warm_start_max_iter) : s.ipopt.max_iter);
      if (at.mult) {
        SetNumeric(app, "warm_start_bound_push", s.ipopt.warm_start_bound_push);
        SetNumeric(app, "warm_start_bound_frac", s.ipopt.warm_start_bound_frac);
        SetNumeric(app, "warm_start_mult_bound_push", s.ipopt.warm_start_mult_bound_push);
        SetNumeric(app, "warm_start_slack_bound_push", s.ipopt.warm_start_slack_bound_push);
        SetNumeric(app, "warm_start_slack_bound_frac", s.ipopt.warm_start_slack_bound_frac);
      }
    }
  }

  /// Runs the attempts in order until one converges or the deadline passes; the iterations,
  /// evaluation time and what happened are added to `st` and `msg`. Returns the last status.
  Ipopt::ApplicationReturnStatus RunAttempts(const std::vector<Attempt>& attempts,
                                             std::chrono::steady_clock::time_point wall0, SolveStats& st,
                                             std::ostringstream& msg) {
    Tnlp& tnlp = *tnlp_;
    Ipopt::ApplicationReturnStatus ret = Ipopt::Internal_Error;
    const MpcRealTimeOptions& rt = settings.ipopt.real_time;
    tnlp.SetDeadline(wall0, rt.enabled ? std::min(settings.ipopt.max_wall_time_s, rt.deadline_s) : settings.ipopt.max_wall_time_s);
    tnlp.KeepFeasibleIterates(rt.enabled, rt.max_violation);
    for (std::size_t a = 0; a < attempts.size(); ++a) {
      const Attempt at = attempts[a];
      PrepareAttempt(at);
      tnlp.ResetAccounting();
      try {
        const IpoptClockScope cheap_task_timers;  // ipopt_clock.hpp
        ret = reoptimize_ok_ ? app_->ReOptimizeTNLP(tnlp_) : app_->OptimizeTNLP(tnlp_);
      } catch (...) {
        ret = Ipopt::Internal_Error;  // Ipopt catches its own; this is belt and braces
      }
      reoptimize_ok_ = ret > Ipopt::Invalid_Problem_Definition && ret != Ipopt::Invalid_Option;
      st.eval_time_s += tnlp.eval_time_s;
      int iters = 0;
      if (Ipopt::IsValid(app_->Statistics())) iters = app_->Statistics()->IterationCount();
      st.iterations += iters;
      st.attempts = static_cast<int>(a + 1);
      st.warm_started = at.warm;
      st.multipliers_warm_started = at.mult;
      st.reference_started = at.track;
      if (a > 0) msg << "; then ";
      msg << (at.track ? "reference-tracking start" : at.mult ? "primal-dual warm start" : at.warm ? "primal warm start" : "cold start") << ": "
          << IpoptStatusName(ret) << " after " << iters << " iterations";
      if (!tnlp.callback_error.empty()) msg << " (callback error: " << tnlp.callback_error << ")";
      const bool ok = ret == Ipopt::Solve_Succeeded || ret == Ipopt::Solved_To_Acceptable_Level;
      if (ok || tnlp.deadline_hit) break;
    }
    return ret;
  }

  /// Status, objective and violations of Ipopt's final iterate.
  void RecordOutcome(Ipopt::ApplicationReturnStatus ret, SolveStats& st) {
    Problem& p = *problem_;
    const Tnlp& tnlp = *tnlp_;
    st.ipopt_status = static_cast<int>(ret);
    st.ipopt_status_name = IpoptStatusName(ret);
    st.status = MapIpoptStatus(ret);
    if (ret == Ipopt::User_Requested_Stop && tnlp.deadline_hit) st.status = MpcStatus::kTimeLimit;
    if (HaveIterate()) {
      st.cost = tnlp.objective;
      st.max_constraint_violation = p.MaxHardViolation(tnlp.x.data());
      st.max_safety_violation = p.MaxSafetyViolation(tnlp.x.data());
    }
  }
  bool HaveIterate() const { return tnlp_->finalized && static_cast<int>(tnlp_->x.size()) == problem_->n(); }

  /// The plan to return: Ipopt's solution, else a fallback (MpcFallback); sets the next warm
  /// start and the plan a later fallback may shift.
  std::vector<double> ChoosePlan(SolveStats& st, std::ostringstream& msg) {
    const MpcSettings& s = settings;
    Problem& p = *problem_;
    const Tnlp& tnlp = *tnlp_;
    const int N = s.horizon_steps;
    const bool have_iterate = HaveIterate();
    std::vector<double> plan;
    if (IsSolved(st.status) && have_iterate) {
      plan = tnlp.x;
      plan_ = tnlp.x;
      prev_ = tnlp.x;
      prev_zl_ = tnlp.z_l;
      prev_zu_ = tnlp.z_u;
      prev_lambda_ = tnlp.lambda;
      has_prev_ = has_plan_ = has_multipliers_ = true;
      fallback_shifts_ = 0;
      return plan;
    }
    if (s.ipopt.real_time.enabled && tnlp.deadline_hit && tnlp.has_feasible) {
      // Real-time mode: the best iterate that satisfied the dynamics and the hard constraints is a
      // plan from the present state; the next solve continues from Ipopt's last iterate.
      plan = tnlp.feasible_x;
      plan_ = plan;
      has_plan_ = true;
      fallback_shifts_ = 0;
      st.fallback = MpcFallback::kDeadlineIterate;
      st.cost = tnlp.feasible_objective;
      msg << "; deadline of " << s.ipopt.real_time.deadline_s << " s: best feasible iterate (of "
          << tnlp.feasible_iterations << ", violation " << tnlp.feasible_violation << ")";
      prev_ = have_iterate ? tnlp.x : plan;
      has_prev_ = true;
      has_multipliers_ = false;
      st.max_constraint_violation = p.MaxHardViolation(plan.data());
      st.max_safety_violation = p.MaxSafetyViolation(plan.data());
      return plan;
    }
    if (has_plan_ && static_cast<int>(plan_.size()) >= p.n_base() && fallback_shifts_ < std::min(s.max_shifted_plan_fallbacks, N - 1)) {
      plan.assign(p.n(), 0.0);
      p.ShiftedStart(plan_.data(), plan.data());
      plan_ = plan;
      ++fallback_shifts_;
      st.fallback = MpcFallback::kShiftedPlan;
      msg << "; fallback: previous plan shifted by one stage (" << fallback_shifts_ << " in a row)";
    } else {
      plan.assign(p.n(), 0.0);
      BrakeInLane(p, plan);
      has_plan_ = false;
      fallback_shifts_ = 0;
      st.fallback = MpcFallback::kBrakeInLane;
      msg << "; fallback: braking in lane at " << s.fallback_decel_mps2 << " m/s^2";
    }
    // The next warm start: after an iteration or time limit, Ipopt's last iterate (the next
    // solve continues the interrupted one instead of starting over and running out again);
    // after any other failure, the fallback plan, or a cold start after braking.
    const bool limited = st.status == MpcStatus::kIterationLimit || st.status == MpcStatus::kTimeLimit;
    if (limited && have_iterate) {
      prev_ = tnlp.x;
      has_prev_ = true;
    } else {
      prev_ = plan;
      has_prev_ = st.fallback == MpcFallback::kShiftedPlan;
    }
    has_multipliers_ = false;
    st.max_constraint_violation = p.MaxHardViolation(plan.data());
    st.max_safety_violation = p.MaxSafetyViolation(plan.data());
    return plan;
  }

  /// Times, states, inputs and first input of the returned plan.
  void FillSolution(double t0_s, const std::vector<double>& plan, MpcSolution& sol) const {
    const MpcSettings& s = settings;
    const int N = s.horizon_steps;
    sol.times_s.resize(N + 1);
    for (int k = 0; k <= N; ++k) sol.times_s(k) = t0_s + k * s.step_s;
    sol.states.resize(N + 1, kNx);
    sol.inputs.resize(N, 2);
    for (int k = 0; k <= N; ++k)
      for (int i = 0; i < kNx; ++i) sol.states(k, i) = plan[Problem::StateIndex(k, i)];
    for (int k = 0; k < N; ++k)
      for (int j = 0; j < 2; ++j) sol.inputs(k, j) = plan[Problem::InputIndex(k, j)];
    sol.first_input.steering_rad = sol.inputs(0, 0);
    sol.first_input.accel_mps2 = sol.inputs(0, 1);
  }

  // Braking in lane. The road runs along X (as the Y bounds assume), so the steering brings the
  // heading back to 0 and holds the centre at its lateral position clamped into the Y bounds: a
  // car that braked with its steering at 0 kept any heading it had and could stop outside the
  // bounds, which made every later problem infeasible. A first-order heading loop (time constant
  // kHeadingTime_s) under a lateral loop that aims at a point kLookahead_m down the road (heading
  // correction at most kMaxHeadingCorrection_rad; by distance, not time, so that it fades as the
  // car stops), steering through the kinematic relation r = v tan(delta) / L, inside the steering
  // and steering-rate limits. Project choices, not tuned to a scenario.
  void BrakeInLane(Problem& p, std::vector<double>& plan) const {
    constexpr double kHeadingTime_s = 0.5, kLookahead_m = 15.0, kMaxHeadingCorrection_rad = 0.1;
    constexpr double kMinSteeringSpeed_mps = 1.0;  // below, the law would ask for full lock
    using Traits = MpcModelTraits<Model>;
    const MpcSettings& s = settings;
    const double wheelbase_m = Traits::Wheelbase(p.model());
    typename Problem::State x = p.x_init();
    const double y_hold_m = std::clamp(x(1), s.min_y_m, s.max_y_m);
    const double max_step_rad = std::isfinite(s.max_steering_rate_radps) ? s.max_steering_rate_radps * s.step_s : kMpcInfinity;
    double steer_rad = p.u_prev()(0);
    for (int k = 0; k <= s.horizon_steps; ++k) {
      for (int i = 0; i < kNx; ++i) plan[Problem::StateIndex(k, i)] = x(i);
      if (k == s.horizon_steps) break;
      const double v_mps = std::max(x(Traits::kSpeed), kMinSteeringSpeed_mps);
      const double heading_goal_rad =
          std::clamp(-(x(1) - y_hold_m) / kLookahead_m, -kMaxHeadingCorrection_rad, kMaxHeadingCorrection_rad);
      const double psi_rad = std::remainder(x(Traits::kPsi), 2.0 * M_PI);
      const double yaw_rate_goal_radps = (heading_goal_rad - psi_rad) / kHeadingTime_s;
      const double wanted_rad = std::atan(wheelbase_m * yaw_rate_goal_radps / v_mps);
      steer_rad = std::clamp(std::clamp(wanted_rad, steer_rad - max_step_rad, steer_rad + max_step_rad),
                             -s.max_steering_rad, s.max_steering_rad);
      typename Problem::Input u;
      u << steer_rad, -s.fallback_decel_mps2;
      plan[Problem::InputIndex(k, 0)] = u(0);
      plan[Problem::InputIndex(k, 1)] = u(1);
      // Hold at standstill rather than reverse (the kinematic model has no standstill hold).
      if (x(Traits::kSpeed) <= s.fallback_decel_mps2 * s.step_s) u(1) = 0.0;
      x = Rk4Step<Model, double>(p.model(), x, u, s.step_s, s.rk4_substeps);
    }
  }

  std::unique_lock<std::recursive_mutex> lock_;  // first member: released last
  std::thread::id owner_;
  Model model_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  std::shared_ptr<Problem> problem_;
  Ipopt::SmartPtr<Tnlp> tnlp_;
  bool reoptimize_ok_ = false;
  bool mu_capped_ = false;  ///< the options hold IpoptSettings::primal_mu_max as mu_max (SetMuCap)
  std::vector<int> prev_ids_;  ///< ids of the obstacles in the last NLP, in order
  bool has_prev_ = false, has_multipliers_ = false, has_plan_ = false;
  int fallback_shifts_ = 0;
  std::vector<double> prev_, prev_zl_, prev_zu_, prev_lambda_;  // next warm start
  std::vector<double> plan_;  // last plan that may be shifted as a fallback
};

}  // namespace

namespace {
// A prediction model whose RK4 discretisation amplifies its decaying modes makes an NLP that
// Ipopt needs hundreds of iterations for (docs/mpc.md, "Low speed"); refuse it up front.
template <typename Model>
void RequireStableDiscretisation(const Model& model, const MpcSettings& s) {
  constexpr double kMaxSpeed_mps = 60.0, kSpeedStep_mps = 0.1;
  const double h = s.step_s / s.rk4_substeps;
  const Rk4StabilityCheck c =
      StraightDrivingRk4Stability(model, MpcModelTraits<Model>::kSpeed, h, 0.0, kMaxSpeed_mps, kSpeedStep_mps);
  if (c.stable()) return;
  int needed = s.rk4_substeps + 1;  // the given count was just found unstable
  while (needed < 64 && !StraightDrivingRk4Stability(model, MpcModelTraits<Model>::kSpeed, s.step_s / needed, 0.0,
                                                    kMaxSpeed_mps, kSpeedStep_mps).stable())
    ++needed;
  std::ostringstream msg;
  msg << "an RK4 sub-step of " << h << " s is unstable for the model's lateral mode at " << c.worst_speed_mps
      << " m/s (amplification " << c.max_amplification << " per sub-step); use rk4_substeps >= " << needed
      << " or blend the dynamic bicycle to the kinematic model up to a higher speed (blend_speed_high_mps: "
      << "MpcDynamicBicycleOptions(), the closed loop's mpc_model)";
  throw InvalidParameter("mpc.rk4_substeps", msg.str());
}
}  // namespace

NonlinearMpc::NonlinearMpc(const DynamicBicycle& model, const MpcSettings& settings) {
  settings.Validate();
  RequireStableDiscretisation(model, settings);
  impl_ = std::make_unique<MpcCore<DynamicBicycle>>(model, settings);
}
NonlinearMpc::NonlinearMpc(const KinematicBicycle& model, const MpcSettings& settings) {
  settings.Validate();
  RequireStableDiscretisation(model, settings);
  impl_ = std::make_unique<MpcCore<KinematicBicycle>>(model, settings);
}
NonlinearMpc::~NonlinearMpc() = default;

MpcSolution NonlinearMpc::Solve(double t0_s, const Eigen::VectorXd& x_init, const ControlInput& u_prev,
                                const MpcReference& reference, const std::vector<VehicleTrack>& obstacles,
                                MpcStart start) {
  return impl_->Solve(t0_s, x_init, u_prev, reference, obstacles, start);
}
void NonlinearMpc::Reset() { impl_->Reset(); }
void NonlinearMpc::SetLateralBounds(double min_y_m, double max_y_m) {
  if (std::isnan(min_y_m) || std::isnan(max_y_m) || !(min_y_m < max_y_m))
    throw InvalidParameter("mpc.min_y_m", "must be < max_y_m (got " + std::to_string(min_y_m) + " and " +
                                              std::to_string(max_y_m) + ")");
  impl_->SetLateralBounds(min_y_m, max_y_m);
}
const MpcSettings& NonlinearMpc::settings() const { return impl_->settings; }
int NonlinearMpc::state_dimension() const { return impl_->nx(); }
Eigen::VectorXd NonlinearMpc::StateVector(const VehicleState& s) const { return impl_->StateVector(s); }

const char* ToString(MpcStatus s) {
  switch (s) {
    case MpcStatus::kSolved: return "solved";
    case MpcStatus::kSolvedAcceptable: return "solved_acceptable";
    case MpcStatus::kIterationLimit: return "iteration_limit";
    case MpcStatus::kTimeLimit: return "time_limit";
    case MpcStatus::kInfeasible: return "infeasible";
    case MpcStatus::kNumericalError: return "numerical_error";
    case MpcStatus::kInternalError: return "internal_error";
  }
  return "unknown";
}
const char* ToString(MpcFallback f) {
  switch (f) {
    case MpcFallback::kNone: return "none";
    case MpcFallback::kShiftedPlan: return "shifted_plan";
    case MpcFallback::kBrakeInLane: return "brake_in_lane";
    case MpcFallback::kDeadlineIterate: return "deadline_iterate";
  }
  return "unknown";
}

}  // namespace safelane
