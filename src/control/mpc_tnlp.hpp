#pragma once
// The Ipopt adapter (private): an Ipopt::TNLP that forwards to MpcProblem, times every
// callback, and never lets an exception cross into Ipopt (a throwing callback returns false,
// which Ipopt reports as an evaluation error, and the message is kept).
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpOrigIpoptNLP.hpp>
#include <IpTNLP.hpp>
#include <IpTNLPAdapter.hpp>
#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "control/mpc_problem.hpp"

namespace safelane::control_internal {

template <typename Model>
class MpcTnlp : public Ipopt::TNLP {
 public:
  using Problem = MpcProblem<Model>;
  explicit MpcTnlp(std::shared_ptr<Problem> problem) : p_(std::move(problem)) {
    x0.assign(p_->n(), 0.0);
    z_l0.assign(p_->n(), 0.0);
    z_u0.assign(p_->n(), 0.0);
    lambda0.assign(p_->m(), 0.0);
  }

  // Starting point, set before each solve.
  std::vector<double> x0, z_l0, z_u0, lambda0;
  bool init_multipliers = false;
  // Result of the last solve.
  std::vector<double> x, z_l, z_u, lambda;
  double objective = 0.0;
  bool finalized = false;
  Ipopt::SolverReturn solver_return = Ipopt::INTERNAL_ERROR;
  // Accounting.
  double eval_time_s = 0.0;
  long evaluations = 0;
  std::string callback_error;
  /// Test hook: scales every Hessian value (a deliberately wrong second derivative when != 1).
  double debug_hessian_scale = 1.0;

  Problem& problem() { return *p_; }

  /// Stop (User_Requested_Stop) at the first iteration that ends after start + limit_s.
  void SetDeadline(std::chrono::steady_clock::time_point start, double limit_s) {
    deadline_ = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(std::min(limit_s, 1e6)));
    deadline_hit = false;
  }
  bool deadline_hit = false;

  /// Real-time mode (IpoptSettings::real_time): from now on, keep the iterate of the regular
  /// (not restoration) phase with the lowest objective among those whose unscaled constraint
  /// violation (dynamics, x_0, rate and lateral-acceleration rows, keep-out rows with their
  /// slacks; the bounds hold at every interior-point iterate) is at most `max_violation`.
  /// Ipopt 3.11's intermediate callback receives no iterate; it is read from Ipopt's data
  /// through the TNLP adapter. Kept across the attempts of one solve (they solve one NLP).
  void KeepFeasibleIterates(bool on, double max_violation) {
    keep_feasible_ = on;
    feasible_max_violation_ = max_violation;
    has_feasible = false;
    feasible_iterations = 0;
  }
  bool has_feasible = false;
  std::vector<double> feasible_x;   ///< the kept iterate (TNLP order)
  double feasible_objective = 0.0;
  double feasible_violation = 0.0;
  int feasible_iterations = 0;      ///< feasible iterates seen in this solve

  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number, Ipopt::Number,
                             Ipopt::Index ls_trials, const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override {
    p_->NoteLineSearchTrials(ls_trials);
    if (keep_feasible_ && mode == Ipopt::RegularMode) Guard([&] { KeepIfFeasible(ip_data, ip_cq); });
    if (std::chrono::steady_clock::now() > deadline_) {
      deadline_hit = true;
      return false;
    }
    return true;
  }

  void ResetAccounting() {
    eval_time_s = 0.0;
    evaluations = 0;
    callback_error.clear();
    finalized = false;
  }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g, Ipopt::Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = p_->n();
    m = p_->m();
    nnz_jac_g = p_->nnz_jac();
    nnz_h_lag = p_->nnz_hess();
    index_style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index, Ipopt::Number* g_l,
                       Ipopt::Number* g_u) override {
    return Guard([&] { p_->Bounds(x_l, x_u, g_l, g_u); });
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* xs, bool init_z, Ipopt::Number* zl,
                          Ipopt::Number* zu, Ipopt::Index m, bool init_lambda, Ipopt::Number* lam) override {
    if (init_x) std::copy(x0.begin(), x0.begin() + n, xs);
    if (init_z) {
      if (!init_multipliers) return false;
      std::copy(z_l0.begin(), z_l0.begin() + n, zl);
      std::copy(z_u0.begin(), z_u0.begin() + n, zu);
    }
    if (init_lambda) {
      if (!init_multipliers) return false;
      std::copy(lambda0.begin(), lambda0.begin() + m, lam);
    }
    return true;
  }
  bool eval_f(Ipopt::Index, const Ipopt::Number* w, bool new_x, Ipopt::Number& obj) override {
    return Timed(new_x, [&] { obj = p_->Objective(w); });
  }
  bool eval_grad_f(Ipopt::Index, const Ipopt::Number* w, bool new_x, Ipopt::Number* grad) override {
    return Timed(new_x, [&] { p_->Gradient(w, grad); });
  }
  bool eval_g(Ipopt::Index, const Ipopt::Number* w, bool new_x, Ipopt::Index, Ipopt::Number* g) override {
    return Timed(new_x, [&] { p_->Constraints(w, g); });
  }
  bool eval_jac_g(Ipopt::Index, const Ipopt::Number* w, bool new_x, Ipopt::Index, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, Ipopt::Number* values) override {
    if (values == nullptr) return Guard([&] { p_->JacobianStructure(rows, cols); });
    return Timed(new_x, [&] { p_->Jacobian(w, values); });
  }
  bool eval_h(Ipopt::Index, const Ipopt::Number* w, bool new_x, Ipopt::Number obj_factor, Ipopt::Index,
              const Ipopt::Number* lam, bool, Ipopt::Index nele, Ipopt::Index* rows, Ipopt::Index* cols,
              Ipopt::Number* values) override {
    if (values == nullptr) return Guard([&] { p_->HessianStructure(rows, cols); });
    return Timed(new_x, [&] {
      p_->Hessian(w, obj_factor, lam, values);
      if (debug_hessian_scale != 1.0)
        for (Ipopt::Index e = 0; e < nele; ++e) values[e] *= debug_hessian_scale;
    });
  }
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* xs, const Ipopt::Number* zl,
                         const Ipopt::Number* zu, Ipopt::Index m, const Ipopt::Number*, const Ipopt::Number* lam,
                         Ipopt::Number obj_value, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    solver_return = status;
    objective = obj_value;
    x.assign(xs, xs + n);
    z_l.assign(zl, zl + n);
    z_u.assign(zu, zu + n);
    lambda.assign(lam, lam + m);
    finalized = true;
  }

 private:
  void KeepIfFeasible(const Ipopt::IpoptData* ip_data, Ipopt::IpoptCalculatedQuantities* ip_cq) {
    if (ip_data == nullptr || ip_cq == nullptr || !Ipopt::IsValid(ip_data->curr())) return;
    auto* orig = dynamic_cast<Ipopt::OrigIpoptNLP*>(Ipopt::GetRawPtr(ip_cq->GetIpoptNLP()));
    if (orig == nullptr) return;  // the restoration phase's problem
    auto* adapter = dynamic_cast<Ipopt::TNLPAdapter*>(Ipopt::GetRawPtr(orig->nlp()));
    if (adapter == nullptr) return;
    const double violation = ip_cq->unscaled_curr_nlp_constraint_violation(Ipopt::NORM_MAX);
    if (!(violation <= feasible_max_violation_)) return;
    ++feasible_iterations;
    const double f = ip_cq->unscaled_curr_f();
    if (has_feasible && !(f < feasible_objective)) return;
    const Ipopt::SmartPtr<const Ipopt::Vector> unscaled_x = orig->NLP_scaling()->unapply_vector_scaling_x(ip_data->curr()->x());
    feasible_x.assign(p_->n(), 0.0);
    adapter->ResortX(*unscaled_x, feasible_x.data());
    feasible_objective = f;
    feasible_violation = violation;
    has_feasible = true;
  }

  template <typename F>
  bool Guard(F&& f) {
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      callback_error = e.what();
    } catch (...) {
      callback_error = "unknown exception";
    }
    return false;
  }
  template <typename F>
  bool Timed(bool new_x, F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    if (new_x) p_->Invalidate();
    const bool ok = Guard(f);
    eval_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++evaluations;
    return ok;
  }

  std::shared_ptr<Problem> p_;
  std::chrono::steady_clock::time_point deadline_ = std::chrono::steady_clock::time_point::max();
  bool keep_feasible_ = false;
  double feasible_max_violation_ = 0.0;
};

}  // namespace safelane::control_internal
