#pragma once
// The MPC's NLP, independent of Ipopt: variables, bounds, objective, constraints and their
// exact sparse first and second derivatives (docs/mpc.md). The Ipopt TNLP in mpc.cpp only
// forwards to this class; the tests check it against finite differences directly.
//
// Layout: w = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N, s_0 .. s_{S-1}] (S slacks when
// the safety constraints are soft). Constraints, in order:
//   x_0 - x_init = 0                                    (n_x)
//   x_{k+1} - RK4(x_k, u_k) = 0,  k = 0..N-1            (N n_x)
//   delta_k - delta_{k-1} in [-rate dt, rate dt]        (N, if a rate limit is set; delta_{-1} = u_prev)
//   a_y(x_k, u_k) in [-a_y,max, a_y,max], k = 1..N-1    (N-1, if a limit is set)
//   ((X_k - X_o) / a)^2 + ((Y_k - Y_o) / b)^p (+ s) >= 1, k = 1..N, per obstacle  (N n_obs)
// Data that change between solves (x_init, u_prev, references, obstacle positions) enter the
// constraint functions, never the bounds, so the structure and bounds are fixed for the life of
// the problem (what Ipopt's ReOptimizeTNLP needs).
//
// Derivatives: the models are translation invariant (their Derivative ignores X and Y), so the
// RK4 step depends on X_k, Y_k only through the identity and its Jacobian and Hessian are
// those of the n_r = n_x - 2 + n_u "reduced" variables (psi, speeds, inputs). They are also
// rotation equivariant, so one pass of the templated model on Dual2<n_r - 1> (exact
// second-order forward AD in the speeds and inputs) gives them all, the heading's in closed
// form (EnsureDerivatives). The constructor checks both properties numerically.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <map>
#include <stdexcept>
#include <utility>
#include <vector>

#include "control/dual2.hpp"
#include "safelane/control/mpc.hpp"
#include "safelane/core/math.hpp"
#include "safelane/dynamics/rk4.hpp"

namespace safelane::control_internal {

template <typename Model>
struct MpcModelTraits;

template <>
struct MpcModelTraits<KinematicBicycle> {
  static constexpr int kSpeed = KinematicBicycle::kV;
  static constexpr int kPsi = KinematicBicycle::kPsi;
  /// Steady-state lateral acceleration v psi' = v^2 sin(beta) / l_r.
  template <typename T>
  static T LateralAccel(const KinematicBicycle& m, const KinematicBicycle::State<T>& x,
                        const KinematicBicycle::Input<T>& u) {
    using std::sin;
    using std::tan;
    const double lf = m.cg_to_front_axle_m(), lr = m.cg_to_rear_axle_m();
    const T beta = Atan(T(lr / (lf + lr) * tan(u(KinematicBicycle::kSteering))));
    return x(kSpeed) * x(kSpeed) * sin(beta) / lr;
  }
  static Eigen::VectorXd StateVector(const VehicleState& s) {
    Eigen::VectorXd x(4);
    x << s.x_m, s.y_m, s.heading_rad, s.speed_mps();
    return x;
  }
  static double Wheelbase(const KinematicBicycle& m) { return m.cg_to_front_axle_m() + m.cg_to_rear_axle_m(); }
};

template <>
struct MpcModelTraits<DynamicBicycle> {
  static constexpr int kSpeed = DynamicBicycle::kVx;
  static constexpr int kPsi = DynamicBicycle::kPsi;
  /// Steady-state lateral acceleration v_x r.
  template <typename T>
  static T LateralAccel(const DynamicBicycle&, const DynamicBicycle::State<T>& x, const DynamicBicycle::Input<T>&) {
    return x(DynamicBicycle::kVx) * x(DynamicBicycle::kR);
  }
  static Eigen::VectorXd StateVector(const VehicleState& s) {
    Eigen::VectorXd x(6);
    x << s.x_m, s.y_m, s.heading_rad, s.vx_mps, s.vy_mps, s.yaw_rate_radps;
    return x;
  }
  static double Wheelbase(const DynamicBicycle& m) { return m.parameters().wheelbase_m(); }
};

/// One obstacle at one stage, as the constraint sees it.
struct ObstacleStage {
  double x_m = 0.0, y_m = 0.0, speed_mps = 0.0;
  /// 1: the lateral term of the keep-out region counts; 0: the ego's Y bounds keep it from ever
  /// getting beside the obstacle at this stage (MpcSafetyOptions::keep_behind_when_beside_unreachable).
  double lateral_weight = 1.0;
};
struct ObstacleData {
  double length_m = 4.5, width_m = 1.8;
  bool ego_follows = true;  ///< obstacle ahead of the ego at t0: ego is the Gipps follower
  double semi_axis_y_m = 2.2;
  std::vector<ObstacleStage> stages;  ///< k = 1..N at index k - 1
};

/// The Y bounds of a solve: the settings' bounds, widened to the initial Y when the car starts
/// outside them (after a fallback, or a plant that drifted): it may not move further out, but
/// the problem stays feasible instead of being infeasible at stage 0 for the rest of the episode.
inline std::pair<double, double> MpcYBounds(const MpcSettings& s, double y_init_m) {
  return {std::min(s.min_y_m, y_init_m), std::max(s.max_y_m, y_init_m)};
}

/// For each obstacle id of `now`, its place in `before`, when `now` is `before` with some
/// obstacles left out (the others in the same order); shorter than `now` otherwise.
inline std::vector<int> KeptObstacles(const std::vector<int>& before, const std::vector<int>& now) {
  std::vector<int> from;
  std::size_t j = 0;
  for (const int id : now) {
    while (j < before.size() && before[j] != id) ++j;
    if (j == before.size()) break;
    from.push_back(static_cast<int>(j++));
  }
  return from;
}

/// A vector whose entries from `block_start` on are per stage and obstacle (index k n_obs + o,
/// k = 0..N-1: the slacks and their bound multipliers, the keep-out rows' multipliers), moved
/// from `before` obstacles to those kept (`from`, KeptObstacles); the entries before the block
/// are copied.
inline std::vector<double> KeepObstacleEntries(const std::vector<double>& v, int block_start, int N, int before,
                                               const std::vector<int>& from) {
  const int now = static_cast<int>(from.size());
  std::vector<double> out(v.begin(), v.begin() + block_start);
  out.resize(block_start + static_cast<std::size_t>(N) * now, 0.0);
  for (int k = 0; k < N; ++k)
    for (int o = 0; o < now; ++o) out[block_start + k * now + o] = v[block_start + k * before + from[o]];
  return out;
}

/// The lateral semi-axis b of the keep-out region against an obstacle of this width.
inline double KeepOutSemiAxisY(const MpcSettings& s, double obstacle_width_m) {
  return s.safety.kind == MpcSafetyOptions::Kind::kGipps
             ? 0.5 * s.ego_geometry.width_m + 0.5 * obstacle_width_m + s.safety.lateral_margin_m
             : s.safety.ellipse_semi_axis_y_m;
}

/// Whether the keep-out constraint against this track can bind at some stage k = 1..N of a
/// solve at t0 with these Y bounds. It cannot when at every stage the obstacle is at least b
/// away from the whole band [min_y, max_y]: then ((Y - Y_o) / b)^p >= 1 for every admissible
/// Y, so g >= 1 whatever X (with lateral weight 1; the weight is 0 only where the obstacle
/// cannot be got beside, i.e. nearer than b). Such an obstacle (a car two lanes away, or one in
/// the next lane while the ego is confined to its own) changes neither the feasible set nor
/// the optimum, only the size of every KKT system. The margin covers Ipopt's bound relaxation
/// (bound_relax_factor, 1e-8 relative) with room to spare.
inline bool KeepOutCanBind(const MpcSettings& s, double t0_s, double min_y_m, double max_y_m, const VehicleTrack& tr) {
  constexpr double kMargin_m = 1e-3;
  const double b = KeepOutSemiAxisY(s, tr.geometry.width_m);
  for (int k = 1; k <= s.horizon_steps; ++k) {
    const double y = tr.trajectory.Sample(t0_s + k * s.step_s).y_m;
    const double gap_to_band = std::max({0.0, min_y_m - y, y - max_y_m});
    if (gap_to_band < b + kMargin_m) return true;
  }
  return false;
}

template <typename Model>
class MpcProblem {
 public:
  static constexpr int kNx = Model::kStates;
  static constexpr int kNu = Model::kInputs;
  static constexpr int kL = kNx + kNu;      ///< variables per stage
  static constexpr int kNr = kNx - 2 + kNu;  ///< reduced variables (all but X, Y)
  using D2 = Dual2<kNr>;
  using Traits = MpcModelTraits<Model>;
  using State = typename Model::template State<double>;
  using Input = typename Model::template Input<double>;
  static constexpr int kSpeed = Traits::kSpeed;
  static constexpr int kPsi = Traits::kPsi;
  static constexpr int kSteer = 0;
  static constexpr int kAccel = 1;

  MpcProblem(const Model& model, const MpcSettings& s, int n_obstacles)
      : model_(model), s_(s), N_(s.horizon_steps), n_obs_(n_obstacles) {
    CheckPlanarEquivariance();
    rate_on_ = std::isfinite(s.max_steering_rate_radps);
    accel_rate_on_ = std::isfinite(s.max_accel_rate_mps3);
    lat_on_ = std::isfinite(s.max_lateral_accel_mps2);
    soft_ = s.safety.soft;
    gipps_ = s.safety.kind == MpcSafetyOptions::Kind::kGipps;
    p_ = s.safety.lateral_exponent;
    along_road_ = s.weights.speed_along_road;
    n_safety_ = N_ * n_obs_;
    n_base_ = N_ * kL + kNx;
    n_ = n_base_ + (soft_ ? n_safety_ : 0);
    row_dyn_ = kNx;
    row_rate_ = row_dyn_ + N_ * kNx;
    row_accel_rate_ = row_rate_ + (rate_on_ ? N_ : 0);
    row_lat_ = row_accel_rate_ + (accel_rate_on_ ? N_ : 0);
    row_safe_ = row_lat_ + (lat_on_ ? N_ - 1 : 0);
    m_ = row_safe_ + n_safety_;
    obstacles_.resize(n_obs_);
    ref_.resize(N_ + 1);
    x_init_ = State::Zero();
    phi_.resize(N_);
    phi_grad_.resize(N_);
    phi_hess_.resize(N_);
    lat_val_.assign(N_, 0.0);
    lat_grad_.resize(N_);
    lat_hess_.resize(N_);
    passes_.resize(N_);
    BuildJacobianStructure();
    BuildHessianStructure();
  }

  int n() const { return n_; }
  int n_base() const { return n_base_; }  ///< states and inputs (the slacks follow)
  int m() const { return m_; }
  int nnz_jac() const { return static_cast<int>(jac_row_.size()); }
  int nnz_hess() const { return static_cast<int>(hess_row_.size()); }
  int horizon() const { return N_; }
  int n_obstacles() const { return n_obs_; }
  void SetLateralBounds(double min_y_m, double max_y_m) {
    s_.min_y_m = min_y_m;
    s_.max_y_m = max_y_m;
  }
  int n_safety() const { return n_safety_; }
  bool soft() const { return soft_; }
  int row_safety() const { return row_safe_; }
  int row_dynamics() const { return row_dyn_; }
  static int StateIndex(int k, int i) { return k * kL + i; }
  static int InputIndex(int k, int j) { return k * kL + kNx + j; }
  int SlackIndex(int j) const { return n_base_ + j; }
  const Model& model() const { return model_; }
  /// Second-order stage passes computed so far (the rest were reused; for tests and benchmarks).
  long stage_passes() const { return stage_passes_; }

  /// Sets the data of one solve: initial state, previous input, references, obstacles.
  void SetData(double t0_s, const State& x_init, const ControlInput& u_prev, const MpcReference& reference,
               const std::vector<VehicleTrack>& obstacles) {
    if (static_cast<int>(obstacles.size()) != n_obs_) throw std::logic_error("MpcProblem: obstacle count changed");
    t0_ = t0_s;
    x_init_ = x_init;
    u_prev_ << u_prev.steering_rad, u_prev.accel_mps2;
    for (int k = 0; k <= N_; ++k) ref_[k] = reference.Sample(t0_s + k * s_.step_s);
    const auto [min_y, max_y] = YBounds();
    for (int o = 0; o < n_obs_; ++o) {
      const VehicleTrack& tr = obstacles[o];
      ObstacleData& d = obstacles_[o];
      d.length_m = tr.geometry.length_m;
      d.width_m = tr.geometry.width_m;
      d.semi_axis_y_m = KeepOutSemiAxisY(s_, tr.geometry.width_m);
      d.ego_follows = tr.trajectory.Sample(t0_s).x_m >= x_init(0);
      d.stages.resize(N_);
      for (int k = 1; k <= N_; ++k) {
        const TrajectoryPoint p = tr.trajectory.Sample(t0_s + k * s_.step_s);
        const double farthest_dy = std::max(std::abs(min_y - p.y_m), std::abs(max_y - p.y_m));
        const bool unreachable = gipps_ && s_.safety.keep_behind_when_beside_unreachable && farthest_dy < d.semi_axis_y_m;
        d.stages[k - 1] = {p.x_m, p.y_m, p.speed_mps * std::cos(p.heading_rad), unreachable ? 0.0 : 1.0};
      }
    }
    Invalidate();
  }

  void Invalidate() {
    // A point whose derivatives came with its values but were never asked for was a trial point
    // the line search rejected: expect the next ones to be rejected too.
    if (derivs_with_values_ && !derivs_asked_) derivs_with_values_next_ = false;
    values_valid_ = false;
    derivs_valid_ = false;
    derivs_with_values_ = false;
    derivs_asked_ = false;
  }

  /// Ipopt's line-search trials in the iteration it has just accepted (its intermediate callback,
  /// called before the next iteration's first trial point). Backtracking comes in runs (the
  /// default problem's cold solve rejects the first trials of three iterations in a row), so
  /// after an iteration that backtracked the next first trial is predicted rejected and gets
  /// its values alone; after one whose first trial was accepted, the values come with the
  /// derivatives. Saves two of the cold solve's three second-order passes at rejected points.
  void NoteLineSearchTrials(int trials) { derivs_with_values_next_ = trials <= 1; }

  /// The bounds on Y of this solve (MpcYBounds).
  std::pair<double, double> YBounds() const { return MpcYBounds(s_, x_init_(1)); }

  void Bounds(double* xl, double* xu, double* gl, double* gu) const {
    const double inf = 2e19;
    for (int i = 0; i < n_; ++i) {
      xl[i] = -inf;
      xu[i] = inf;
    }
    const auto [min_y, max_y] = YBounds();
    for (int k = 0; k <= N_; ++k) {
      if (std::isfinite(min_y)) xl[StateIndex(k, 1)] = min_y;
      if (std::isfinite(max_y)) xu[StateIndex(k, 1)] = max_y;
      // Not at k = 0: x_0 is fixed to x_init by the first constraint rows.
      if (k > 0 && std::isfinite(s_.min_speed_mps)) xl[StateIndex(k, kSpeed)] = s_.min_speed_mps;
    }
    for (int k = 0; k < N_; ++k) {
      xl[InputIndex(k, kSteer)] = -s_.max_steering_rad;
      xu[InputIndex(k, kSteer)] = s_.max_steering_rad;
      xl[InputIndex(k, kAccel)] = s_.min_accel_mps2;
      xu[InputIndex(k, kAccel)] = s_.max_accel_mps2;
    }
    if (soft_)
      for (int j = 0; j < n_safety_; ++j) xl[SlackIndex(j)] = 0.0;
    for (int r = 0; r < row_rate_; ++r) gl[r] = gu[r] = 0.0;
    for (int k = 0; k < (rate_on_ ? N_ : 0); ++k) {
      gl[row_rate_ + k] = -s_.max_steering_rate_radps * s_.step_s;
      gu[row_rate_ + k] = s_.max_steering_rate_radps * s_.step_s;
    }
    for (int k = 0; k < (accel_rate_on_ ? N_ : 0); ++k) {
      gl[row_accel_rate_ + k] = -s_.max_accel_rate_mps3 * s_.step_s;
      gu[row_accel_rate_ + k] = s_.max_accel_rate_mps3 * s_.step_s;
    }
    for (int k = 0; k < (lat_on_ ? N_ - 1 : 0); ++k) {
      gl[row_lat_ + k] = -s_.max_lateral_accel_mps2;
      gu[row_lat_ + k] = s_.max_lateral_accel_mps2;
    }
    for (int j = 0; j < n_safety_; ++j) {
      gl[row_safe_ + j] = 1.0;
      gu[row_safe_ + j] = inf;
    }
  }

  void JacobianStructure(int* rows, int* cols) const {
    std::copy(jac_row_.begin(), jac_row_.end(), rows);
    std::copy(jac_col_.begin(), jac_col_.end(), cols);
  }
  void HessianStructure(int* rows, int* cols) const {
    std::copy(hess_row_.begin(), hess_row_.end(), rows);
    std::copy(hess_col_.begin(), hess_col_.end(), cols);
  }

  /// The speed the cost tracks and its first derivatives: the body speed, or (weights.
  /// speed_along_road) its component along the road u = v cos psi (v_x cos psi for the dynamic
  /// model). With the body speed a car held back by a keep-out constraint keeps its speed up by
  /// weaving, covering less road at the same v (it did, braking behind a truck). The dynamic
  /// model's -v_y sin psi is left out: it makes the term indefinite in (psi, v_y) (Hessian
  /// determinant -(u - v_ref)^2 at psi = 0), which cost the cold solves 30-60 % more iterations.
  /// The factor of w_da in the change term of stage k: 1 from k = 1 on; at k = 0 (a_0 - a_prev)
  /// first_accel_change_factor, or 0 when the first change is not penalised.
  double AccelChangeFactor(int k) const {
    if (k > 0) return 1.0;
    return s_.weights.penalise_first_input_change ? s_.weights.first_accel_change_factor : 0.0;
  }
  struct SpeedTerm {
    double value, d_speed, d_psi;
  };
  SpeedTerm TrackedSpeed(const double* x) const {
    if (!along_road_) return {x[kSpeed], 1.0, 0.0};
    const double c = std::cos(x[kPsi]), sn = std::sin(x[kPsi]);
    return {x[kSpeed] * c, c, -x[kSpeed] * sn};
  }
  /// obj_factor times the Hessian of sum_k f_k w_v (u_k - v_ref)^2 over (psi, v):
  /// 2 w_v (grad u grad u' + (u - v_ref) Hess u), with d2u/dpsi2 = -u and d2u/dpsi dv = -sin psi.
  void AddSpeedCostHessian(const double* w, double obj_factor, double* v) const {
    const MpcWeights& q = s_.weights;
    for (int k = 0; k <= N_; ++k) {
      const double f = k < N_ ? 1.0 : q.terminal_factor;
      if (f == 0.0) continue;
      const double* x = w + k * kL;
      const SpeedTerm u = TrackedSpeed(x);
      const double c2 = 2.0 * obj_factor * f * q.speed, e = u.value - ref_[k].speed_mps;
      const int* idx = &hess_speed_[k * kSpeedHess];
      v[idx[0]] += c2 * (u.d_psi * u.d_psi - e * u.value);
      v[idx[1]] += c2 * (u.d_speed * u.d_psi - e * std::sin(x[kPsi]));
      v[idx[2]] += c2 * u.d_speed * u.d_speed;
    }
  }

  // ---- objective -----------------------------------------------------------------------
  double Objective(const double* w) const {
    const MpcWeights& q = s_.weights;
    double J = 0.0;
    for (int k = 0; k <= N_; ++k) {
      const double f = k < N_ ? 1.0 : q.terminal_factor;
      if (f == 0.0) continue;
      const double* x = w + k * kL;
      J += f * (q.lateral_offset * Square(x[1] - ref_[k].y_m) + q.heading * Square(x[kPsi] - ref_[k].heading_rad) +
                q.speed * Square(TrackedSpeed(x).value - ref_[k].speed_mps));
    }
    for (int k = 0; k < N_; ++k) {
      const double* u = w + k * kL + kNx;
      const double dp = k == 0 ? u_prev_(0) : w[InputIndex(k - 1, kSteer)];
      const double ap = k == 0 ? u_prev_(1) : w[InputIndex(k - 1, kAccel)];
      const double c = k > 0 || q.penalise_first_input_change ? 1.0 : 0.0;
      const double fa = k > 0 ? 1.0 : q.first_accel_change_factor;  // c * fa = AccelChangeFactor(k)
      J += q.steering * Square(u[kSteer]) + q.accel * Square(u[kAccel]) +
           c * (q.steering_change * Square(u[kSteer] - dp) + fa * q.accel_change * Square(u[kAccel] - ap));
    }
    if (soft_)
      for (int j = 0; j < n_safety_; ++j) {
        const double sj = w[SlackIndex(j)];
        J += s_.safety.l1_penalty * sj + s_.safety.quadratic_penalty * sj * sj;
      }
    return J;
  }

  void Gradient(const double* w, double* grad) const {
    const MpcWeights& q = s_.weights;
    std::fill(grad, grad + n_, 0.0);
    for (int k = 0; k <= N_; ++k) {
      const double f = k < N_ ? 1.0 : q.terminal_factor;
      if (f == 0.0) continue;
      const double* x = w + k * kL;
      double* g = grad + k * kL;
      g[1] += 2.0 * f * q.lateral_offset * (x[1] - ref_[k].y_m);
      g[kPsi] += 2.0 * f * q.heading * (x[kPsi] - ref_[k].heading_rad);
      const SpeedTerm u = TrackedSpeed(x);
      const double e = 2.0 * f * q.speed * (u.value - ref_[k].speed_mps);
      g[kSpeed] += e * u.d_speed;
      g[kPsi] += e * u.d_psi;
    }
    for (int k = 0; k < N_; ++k) {
      const double* u = w + k * kL + kNx;
      double* g = grad + k * kL + kNx;
      const double dp = k == 0 ? u_prev_(0) : w[InputIndex(k - 1, kSteer)];
      const double ap = k == 0 ? u_prev_(1) : w[InputIndex(k - 1, kAccel)];
      const double c = k > 0 || q.penalise_first_input_change ? 1.0 : 0.0;
      const double dd = 2.0 * c * q.steering_change * (u[kSteer] - dp);
      const double da = 2.0 * AccelChangeFactor(k) * q.accel_change * (u[kAccel] - ap);
      g[kSteer] += 2.0 * q.steering * u[kSteer] + dd;
      g[kAccel] += 2.0 * q.accel * u[kAccel] + da;
      if (k > 0) {
        grad[InputIndex(k - 1, kSteer)] -= dd;
        grad[InputIndex(k - 1, kAccel)] -= da;
      }
    }
    if (soft_)
      for (int j = 0; j < n_safety_; ++j)
        grad[SlackIndex(j)] = s_.safety.l1_penalty + 2.0 * s_.safety.quadratic_penalty * w[SlackIndex(j)];
  }

  // ---- constraints ---------------------------------------------------------------------
  void Constraints(const double* w, double* g) {
    // The second-order pass gives the values as well, so at a point Ipopt will differentiate
    // (an accepted trial point) the separate double pass is wasted work (warm closed loop of
    // the default problem: evaluation share 6.8-7.0 % instead of 7.6 %). At a rejected trial
    // point the second-order pass is the waste (more than 3.5 double passes), so the values
    // come with the derivatives only while the line search accepts its first trials.
    if (!values_valid_ && derivs_with_values_next_) {
      EnsureDerivatives(w);
      derivs_with_values_ = true;
    }
    EnsureValues(w);
    for (int i = 0; i < kNx; ++i) g[i] = w[i] - x_init_(i);
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kNx; ++i) g[row_dyn_ + k * kNx + i] = w[StateIndex(k + 1, i)] - phi_[k](i);
    if (rate_on_)
      for (int k = 0; k < N_; ++k)
        g[row_rate_ + k] = w[InputIndex(k, kSteer)] - (k == 0 ? u_prev_(0) : w[InputIndex(k - 1, kSteer)]);
    if (accel_rate_on_)
      for (int k = 0; k < N_; ++k)
        g[row_accel_rate_ + k] = w[InputIndex(k, kAccel)] - (k == 0 ? u_prev_(1) : w[InputIndex(k - 1, kAccel)]);
    if (lat_on_)
      for (int k = 1; k < N_; ++k) g[row_lat_ + k - 1] = lat_val_[k];
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) {
        const int j = SafetyIndex(k, o);
        g[row_safe_ + j] = SafetyValue(w, k, o) + (soft_ ? w[SlackIndex(j)] : 0.0);
      }
  }

  void Jacobian(const double* w, double* v) {
    AskDerivatives(w);
    int e = 0;
    for (int i = 0; i < kNx; ++i) v[e++] = 1.0;
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kNx; ++i) {
        v[e++] = 1.0;
        if (i < 2) v[e++] = -1.0;
        for (int r = 0; r < kNr; ++r) v[e++] = -phi_grad_[k](i, r);
      }
    if (rate_on_)
      for (int k = 0; k < N_; ++k) {
        v[e++] = 1.0;
        if (k > 0) v[e++] = -1.0;
      }
    if (accel_rate_on_)
      for (int k = 0; k < N_; ++k) {
        v[e++] = 1.0;
        if (k > 0) v[e++] = -1.0;
      }
    if (lat_on_)
      for (int k = 1; k < N_; ++k)
        for (int r = 0; r < kNr; ++r) v[e++] = lat_grad_[k](r);
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) {
        SafetyDerivatives sd = SafetyDerivs(w, k, o);
        v[e++] = sd.gx;
        v[e++] = sd.gy;
        if (gipps_) v[e++] = sd.gv;
        if (soft_) v[e++] = 1.0;
      }
  }

  /// Hessian of the Lagrangian obj_factor f + lambda' g (lower triangle, in HessianStructure order).
  void Hessian(const double* w, double obj_factor, const double* lambda, double* v) {
    const int nnz = nnz_hess();
    for (int e = 0; e < nnz; ++e) v[e] = obj_factor * hess_cost_[e];
    if (along_road_) AddSpeedCostHessian(w, obj_factor, v);
    if (lambda == nullptr) return;
    AskDerivatives(w);
    for (int k = 0; k < N_; ++k) {
      // The stage's weighted second derivatives are summed in a local block first and
      // scattered once (kHess entries per stage, not kHess per constraint row).
      std::array<double, D2::kHess> block{};
      for (int i = 0; i < kNx; ++i) {
        const double l = -lambda[row_dyn_ + k * kNx + i];
        if (l == 0.0) continue;
        const double* h = phi_hess_[k].data() + i * D2::kHess;
        for (int t = 0; t < D2::kHess; ++t) block[t] += l * h[t];
      }
      if (lat_on_ && k >= 1) {
        const double l = lambda[row_lat_ + k - 1];
        for (int t = 0; t < D2::kHess; ++t) block[t] += l * lat_hess_[k](t);
      }
      const int* idx = &hess_stage_[k * D2::kHess];
      for (int t = 0; t < D2::kHess; ++t) v[idx[t]] += block[t];
    }
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) {
        const int j = SafetyIndex(k, o);
        const double l = lambda[row_safe_ + j];
        if (l == 0.0) continue;
        const SafetyDerivatives sd = SafetyDerivs(w, k, o);
        const int* idx = &hess_safe_[4 * j];
        v[idx[0]] += l * sd.hxx;
        v[idx[1]] += l * sd.hyy;
        if (gipps_) {
          v[idx[2]] += l * sd.hvv;
          v[idx[3]] += l * sd.hxv;
        }
      }
  }

  // ---- starting points and helpers -----------------------------------------------------
  /// Zero inputs, states rolled out from x_init with RK4, slacks at the violation.
  void ColdStart(double* w) const {
    std::fill(w, w + n_, 0.0);
    State x = x_init_;
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < kNx; ++i) w[StateIndex(k, i)] = x(i);
      if (k < N_) x = Rk4Step<Model, double>(model_, x, Input::Zero(), s_.step_s, s_.rk4_substeps);
    }
    InitSlacks(w);
  }

  /// The previous solution shifted by one stage (last input repeated, last state rolled out),
  /// x_0 set to x_init, slacks at the violation.
  void ShiftedStart(const double* prev, double* w) const {
    ShiftStages(prev, w);
    for (int j = 0; j < kNu; ++j) w[InputIndex(N_ - 1, j)] = prev[InputIndex(N_ - 1, j)];
    State xl;
    Input ul;
    for (int i = 0; i < kNx; ++i) xl(i) = w[StateIndex(N_ - 1, i)];
    for (int j = 0; j < kNu; ++j) ul(j) = w[InputIndex(N_ - 1, j)];
    const State xn = Rk4Step<Model, double>(model_, xl, ul, s_.step_s, s_.rk4_substeps);
    for (int i = 0; i < kNx; ++i) w[StateIndex(N_, i)] = xn(i);
    for (int i = 0; i < kNx; ++i) w[StateIndex(0, i)] = x_init_(i);
    InitSlacks(w);
  }

  /// A start that already drives the reference (MpcStart::kTrackReference): the steering of a
  /// pure-pursuit law aimed at the reference's lateral position one preview time ahead (Coulter,
  /// CMU-RI-TR-92-01, 1992: delta = atan(2 L sin(alpha) / l_d), alpha the angle from the heading
  /// to the aim point at look-ahead distance l_d), within the steering bound and rate; the
  /// accelerations of the shifted previous solution (`prev`, or zero when null); the states
  /// rolled out from x_init with RK4, slacks at the violation. Where the reference jumps (a lane
  /// change starts) the shifted plan still keeps the old lane, and a primal start from it has to
  /// move the whole lateral profile through the new keep-out rows.
  void TrackingStart(const double* prev, double* w) const {
    if (prev)
      ShiftedStart(prev, w);
    else
      ColdStart(w);
    constexpr double kPreview_s = 1.0;       // project choice: a quarter of a highway lane change
    constexpr double kMinLookAhead_m = 5.0;  // keeps the law defined at low speed
    const int preview_stages = std::max(1, static_cast<int>(std::lround(kPreview_s / s_.step_s)));
    const double wheelbase_m = MpcModelTraits<Model>::Wheelbase(model_);
    const double max_change_rad = s_.max_steering_rate_radps * s_.step_s;
    double last_steering = u_prev_(0);
    State x = x_init_;
    for (int k = 0; k <= N_; ++k) {
      for (int i = 0; i < kNx; ++i) w[StateIndex(k, i)] = x(i);
      if (k == N_) break;
      const double look_ahead_m = std::max(kMinLookAhead_m, std::abs(x(kSpeed)) * kPreview_s);
      const double aim_y_m = ref_[std::min(k + preview_stages, N_)].y_m;
      const double alpha = std::atan2(aim_y_m - x(1), look_ahead_m) - x(kPsi);
      double steering = std::atan(2.0 * wheelbase_m * std::sin(alpha) / look_ahead_m);
      steering = std::clamp(steering, last_steering - max_change_rad, last_steering + max_change_rad);
      steering = std::clamp(steering, -s_.max_steering_rad, s_.max_steering_rad);
      last_steering = steering;
      w[InputIndex(k, 0)] = steering;
      Input u;
      for (int j = 0; j < kNu; ++j) u(j) = w[InputIndex(k, j)];
      x = Rk4Step<Model, double>(model_, x, u, s_.step_s, s_.rk4_substeps);
    }
    InitSlacks(w);
  }

  /// Shifts per-variable multipliers (bounds) by one stage; slack entries by one stage per obstacle.
  void ShiftVariableVector(const double* prev, double* out) const {
    ShiftStages(prev, out);
    for (int i = 0; i < kNx; ++i) out[StateIndex(N_, i)] = prev[StateIndex(N_, i)];
    for (int j = 0; j < kNu; ++j) out[InputIndex(N_ - 1, j)] = prev[InputIndex(N_ - 1, j)];
    if (soft_) ShiftSafetyBlock(prev + n_base_, out + n_base_);
  }
  /// Shifts constraint multipliers by one stage.
  void ShiftConstraintVector(const double* prev, double* out) const {
    for (int i = 0; i < kNx; ++i) out[i] = prev[row_dyn_ + i];
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kNx; ++i)
        out[row_dyn_ + k * kNx + i] = prev[row_dyn_ + std::min(k + 1, N_ - 1) * kNx + i];
    if (rate_on_)
      for (int k = 0; k < N_; ++k) out[row_rate_ + k] = prev[row_rate_ + std::min(k + 1, N_ - 1)];
    if (accel_rate_on_)
      for (int k = 0; k < N_; ++k) out[row_accel_rate_ + k] = prev[row_accel_rate_ + std::min(k + 1, N_ - 1)];
    if (lat_on_)
      for (int k = 0; k < N_ - 1; ++k) out[row_lat_ + k] = prev[row_lat_ + std::min(k + 1, N_ - 2)];
    ShiftSafetyBlock(prev + row_safe_, out + row_safe_);
  }

  /// a = d_safe with its floor (L_l + L_f)/2 + d_0 reached smoothly: floor + 0.5 (x + sqrt(x^2 +
  /// eps^2)), x = unbounded - floor, eps = gipps_floor_smoothing_m. The exact max has a kink where
  /// the leader's speed term cancels the follower's (both slow, or a leader predicted to speed
  /// up), on which Ipopt cycled until its iteration limit. The smooth one exceeds the exact
  /// distance by at most eps / 2, at the kink: the MPC keeps slightly more distance, never less.
  Dual2<1> SemiAxisX(double ego_speed, const ObstacleData& d, const ObstacleStage& os) const {
    const Dual2<1> v = Dual2<1>::Variable(ego_speed, 0);
    const double le = s_.ego_geometry.length_m;
    const GippsParameters& g = s_.safety.gipps;
    const Dual2<1> unbounded = d.ego_follows
                                   ? GippsSafeDistanceUnbounded<Dual2<1>>(v, Dual2<1>(os.speed_mps), le, d.length_m, g)
                                   : GippsSafeDistanceUnbounded<Dual2<1>>(Dual2<1>(os.speed_mps), v, d.length_m, le, g);
    const double floor_m = GippsSafeDistanceFloor(le, d.length_m, g);  // symmetric in the two lengths
    const double eps = s_.safety.gipps_floor_smoothing_m;
    if (eps == 0.0) return ValueOf(unbounded) > floor_m ? unbounded : Dual2<1>(floor_m);  // GippsSafeDistance
    const Dual2<1> x = unbounded - floor_m;
    const double r = std::sqrt(x.v * x.v + eps * eps);
    return floor_m + Chain(x, 0.5 * (x.v + r), 0.5 * (1.0 + x.v / r), 0.5 * eps * eps / (r * r * r));
  }

  /// Safety value g (without slack) for stage k = 1..N, obstacle o: >= 1 is safe.
  double SafetyValue(const double* w, int k, int o) const {
    const ObstacleData& d = obstacles_[o];
    const ObstacleStage& os = d.stages[k - 1];
    const double a = gipps_ ? SemiAxisX(w[StateIndex(k, kSpeed)], d, os).value() : s_.safety.ellipse_semi_axis_x_m;
    const double dx = (w[StateIndex(k, 0)] - os.x_m) / a;
    const double dy = (w[StateIndex(k, 1)] - os.y_m) / d.semi_axis_y_m;
    return dx * dx + os.lateral_weight * IntPow(dy, p_);
  }
  /// max over safety constraints of max(0, 1 - g).
  double MaxSafetyViolation(const double* w) const {
    double worst = 0.0;
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) worst = std::max(worst, 1.0 - SafetyValue(w, k, o));
    return worst;
  }
  /// Largest violation of the hard constraints (all but the safety rows when soft) and of the bounds.
  double MaxHardViolation(const double* w) {
    std::vector<double> g(m_), gl(m_), gu(m_), xl(n_), xu(n_);
    Bounds(xl.data(), xu.data(), gl.data(), gu.data());
    Invalidate();
    Constraints(w, g.data());
    double worst = 0.0;
    const int last = soft_ ? row_safe_ : m_;
    for (int r = 0; r < last; ++r) worst = std::max({worst, gl[r] - g[r], g[r] - gu[r]});
    for (int i = 0; i < n_; ++i) worst = std::max({worst, xl[i] - w[i], w[i] - xu[i]});
    return worst;
  }
  const State& x_init() const { return x_init_; }
  const Eigen::Vector2d& u_prev() const { return u_prev_; }
  const std::vector<ObstacleData>& obstacles() const { return obstacles_; }
  int SafetyIndex(int k, int o) const { return (k - 1) * n_obs_ + o; }

 private:
  struct SafetyDerivatives {
    double gx, gy, gv, hxx, hyy, hvv, hxv;
  };

  static double IntPow(double x, int p) {
    double r = 1.0;
    for (int i = 0; i < p; ++i) r *= x;
    return r;
  }

  SafetyDerivatives SafetyDerivs(const double* w, int k, int o) const {
    const ObstacleData& d = obstacles_[o];
    const ObstacleStage& os = d.stages[k - 1];
    double a = s_.safety.ellipse_semi_axis_x_m, da = 0.0, d2a = 0.0;
    if (gipps_) {
      const Dual2<1> ad = SemiAxisX(w[StateIndex(k, kSpeed)], d, os);
      a = ad.v;
      da = ad.g[0];
      d2a = ad.h[0];
    }
    const double b = d.semi_axis_y_m;
    const double ex = w[StateIndex(k, 0)] - os.x_m;
    const double ey = (w[StateIndex(k, 1)] - os.y_m) / b;
    const double ia2 = 1.0 / (a * a);
    SafetyDerivatives r{};
    r.gx = 2.0 * ex * ia2;
    r.gy = os.lateral_weight * p_ * IntPow(ey, p_ - 1) / b;
    r.hxx = 2.0 * ia2;
    r.hyy = os.lateral_weight * p_ * (p_ - 1) * IntPow(ey, p_ - 2) / (b * b);
    // d/da (a^-2) = -2 a^-3, d2/da2 = 6 a^-4
    r.gv = ex * ex * (-2.0 * ia2 / a) * da;
    r.hxv = 2.0 * ex * (-2.0 * ia2 / a) * da;
    r.hvv = ex * ex * (6.0 * ia2 * ia2 * da * da - 2.0 * ia2 / a * d2a);
    return r;
  }

  // Stage k <- stage k + 1 for k = 0..N-2; x_{N-1} <- x_N (there is no u_N: the caller sets u_{N-1}).
  void ShiftStages(const double* prev, double* out) const {
    for (int k = 0; k + 1 < N_; ++k)
      for (int i = 0; i < kL; ++i) out[k * kL + i] = prev[(k + 1) * kL + i];
    for (int i = 0; i < kNx; ++i) out[StateIndex(N_ - 1, i)] = prev[StateIndex(N_, i)];
  }

  void ShiftSafetyBlock(const double* prev, double* out) const {
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) out[SafetyIndex(k, o)] = prev[SafetyIndex(std::min(k + 1, N_), o)];
  }

  void InitSlacks(double* w) const {
    if (!soft_) return;
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) w[SlackIndex(SafetyIndex(k, o))] = std::max(0.0, 1.0 - SafetyValue(w, k, o));
  }

  void StageInputs(const double* w, int k, State& x, Input& u) const {
    for (int i = 0; i < kNx; ++i) x(i) = w[StateIndex(k, i)];
    for (int j = 0; j < kNu; ++j) u(j) = w[InputIndex(k, j)];
  }

  /// Derivatives Ipopt asks for: the point was accepted. Values computed alone before (a
  /// rejected trial predicted) mean the next trial is predicted accepted again (unless
  /// NoteLineSearchTrials says otherwise before it).
  void AskDerivatives(const double* w) {
    if (values_valid_ && !derivs_valid_) derivs_with_values_next_ = true;
    derivs_asked_ = true;
    EnsureDerivatives(w);
  }

  void EnsureValues(const double* w) {
    if (values_valid_) return;
    State x;
    Input u;
    for (int k = 0; k < N_; ++k) {
      StageInputs(w, k, x, u);
      phi_[k] = Rk4Step<Model, double>(model_, x, u, s_.step_s, s_.rk4_substeps);
      if (lat_on_) lat_val_[k] = Traits::template LateralAccel<double>(model_, x, u);
    }
    values_valid_ = true;
  }

  // The RK4 step's derivatives in one pass on Dual2<kNr - 1>. The models are planar rigid-body
  // models, equivariant under rotations of the road plane as well as translations (the
  // constructor checks both numerically): with d = RK4(0, 0, 0, v, u) the step taken from the
  // origin at heading 0 (v the body-frame speeds, u the inputs) and R(psi) the rotation by psi,
  //   RK4(X, Y, psi, v, u) = ((X, Y) + R(psi) (d_X, d_Y), psi + d_psi, d_v).
  // So the pass seeds only v and u (psi and the position are constants), and the derivatives in
  // psi follow in closed form: d/dpsi R = R J and d2/dpsi2 R = -R, J the rotation by pi/2. One
  // variable fewer makes the second-order pass, most of the evaluation time, about a third cheaper.
  //
  // The pass of a stage depends on nothing but its speeds and inputs (the model and step are
  // fixed for the life of the problem), so it is kept with those values as its key and reused
  // when a later evaluation point has them bit for bit: Ipopt evaluates the Jacobian at the
  // starting point for its gradient-based scaling and again after pushing that point off its
  // bounds (usually only slacks move), and a warm start's stage k is the previous solution's
  // stage k + 1, whose pass is the last one made there. A warm solve of one iteration then
  // takes about one pass instead of three.
  void EnsureDerivatives(const double* w) {
    if (derivs_valid_) return;
    static_assert(kPsi == 2, "layout: X, Y, psi, then the body-frame speeds");
    for (int k = 0; k < N_; ++k) {
      StageKey key;
      for (int i = kPsi + 1; i < kNx; ++i) key[i - kPsi - 1] = w[StateIndex(k, i)];
      for (int j = 0; j < kNu; ++j) key[kNx - kPsi - 1 + j] = w[InputIndex(k, j)];
      StagePass& pass = passes_[k];
      if (!pass.Matches(key)) {
        if (k + 1 < N_ && passes_[k + 1].Matches(key)) {
          pass = passes_[k + 1];
        } else {
          SV x;
          IV u;
          for (int i = 0; i <= kPsi; ++i) x(i) = DV(0.0);
          for (int i = kPsi + 1; i < kNx; ++i) x(i) = DV::Variable(key[i - kPsi - 1], i - kPsi - 1);
          for (int j = 0; j < kNu; ++j) u(j) = DV::Variable(key[kNx - kPsi - 1 + j], kNx - kPsi - 1 + j);
          pass.d = Rk4Step<Model, DV>(model_, x, u, s_.step_s, s_.rk4_substeps);
          if (lat_on_) pass.lat = Traits::template LateralAccel<DV>(model_, x, u);
          pass.key = key;
          pass.valid = true;
          ++stage_passes_;
        }
      }
      const SV& d = pass.d;
      const double psi = w[StateIndex(k, kPsi)];
      const double c = std::cos(psi), sn = std::sin(psi);
      const DV& dx = d(0);
      const DV& dy = d(1);
      State& phi = phi_[k];
      auto& G = phi_grad_[k];
      auto& H = phi_hess_[k];
      phi(0) = w[StateIndex(k, 0)] + c * dx.v - sn * dy.v;
      phi(1) = w[StateIndex(k, 1)] + sn * dx.v + c * dy.v;
      phi(kPsi) = psi + d(kPsi).v;
      for (int i = kPsi + 1; i < kNx; ++i) phi(i) = d(i).v;
      // Reduced variable 0 is psi; reduced variable r >= 1 is variable r - 1 of the pass.
      G.col(0).setZero();
      G(0, 0) = -sn * dx.v - c * dy.v;
      G(1, 0) = c * dx.v - sn * dy.v;
      G(kPsi, 0) = 1.0;
      for (int r = 1; r < kNr; ++r) {
        G(0, r) = c * dx.g[r - 1] - sn * dy.g[r - 1];
        G(1, r) = sn * dx.g[r - 1] + c * dy.g[r - 1];
        for (int i = kPsi; i < kNx; ++i) G(i, r) = d(i).g[r - 1];
      }
      H.setZero();
      H(D2::Index(0, 0), 0) = -c * dx.v + sn * dy.v;
      H(D2::Index(0, 0), 1) = -sn * dx.v - c * dy.v;
      for (int r = 1; r < kNr; ++r) {
        H(D2::Index(r, 0), 0) = -sn * dx.g[r - 1] - c * dy.g[r - 1];
        H(D2::Index(r, 0), 1) = c * dx.g[r - 1] - sn * dy.g[r - 1];
        for (int q = 1; q <= r; ++q) {
          const int t = D2::Index(r, q), tv = DV::Index(r - 1, q - 1);
          H(t, 0) = c * dx.h[tv] - sn * dy.h[tv];
          H(t, 1) = sn * dx.h[tv] + c * dy.h[tv];
          for (int i = kPsi; i < kNx; ++i) H(t, i) = d(i).h[tv];
        }
      }
      if (lat_on_) {
        // The lateral acceleration depends on the body-frame speeds and inputs only.
        const DV& ay = pass.lat;
        lat_val_[k] = ay.v;
        lat_grad_[k](0) = 0.0;
        for (int r = 1; r < kNr; ++r) lat_grad_[k](r) = ay.g[r - 1];
        lat_hess_[k].setZero();
        for (int r = 1; r < kNr; ++r)
          for (int q = 1; q <= r; ++q) lat_hess_[k](D2::Index(r, q)) = ay.h[DV::Index(r - 1, q - 1)];
      }
    }
    values_valid_ = true;
    derivs_valid_ = true;
  }

  // Local index (within a stage's [x, u]) of reduced variable r.
  static int ReducedLocal(int r) { return r + 2; }

  void AddJac(int r, int c) {
    jac_row_.push_back(r);
    jac_col_.push_back(c);
  }
  void BuildJacobianStructure() {
    for (int i = 0; i < kNx; ++i) AddJac(i, StateIndex(0, i));
    for (int k = 0; k < N_; ++k)
      for (int i = 0; i < kNx; ++i) {
        const int row = row_dyn_ + k * kNx + i;
        AddJac(row, StateIndex(k + 1, i));
        if (i < 2) AddJac(row, StateIndex(k, i));
        for (int r = 0; r < kNr; ++r) AddJac(row, k * kL + ReducedLocal(r));
      }
    if (rate_on_)
      for (int k = 0; k < N_; ++k) {
        AddJac(row_rate_ + k, InputIndex(k, kSteer));
        if (k > 0) AddJac(row_rate_ + k, InputIndex(k - 1, kSteer));
      }
    if (accel_rate_on_)
      for (int k = 0; k < N_; ++k) {
        AddJac(row_accel_rate_ + k, InputIndex(k, kAccel));
        if (k > 0) AddJac(row_accel_rate_ + k, InputIndex(k - 1, kAccel));
      }
    if (lat_on_)
      for (int k = 1; k < N_; ++k)
        for (int r = 0; r < kNr; ++r) AddJac(row_lat_ + k - 1, k * kL + ReducedLocal(r));
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) {
        const int j = SafetyIndex(k, o);
        AddJac(row_safe_ + j, StateIndex(k, 0));
        AddJac(row_safe_ + j, StateIndex(k, 1));
        if (gipps_) AddJac(row_safe_ + j, StateIndex(k, kSpeed));
        if (soft_) AddJac(row_safe_ + j, SlackIndex(j));
      }
  }

  int HessEntry(int a, int b) {
    if (a < b) std::swap(a, b);
    const auto key = std::make_pair(a, b);
    auto it = hess_map_.find(key);
    if (it != hess_map_.end()) return it->second;
    const int e = static_cast<int>(hess_row_.size());
    hess_map_.emplace(key, e);
    hess_row_.push_back(a);
    hess_col_.push_back(b);
    return e;
  }
  void AddCost(int a, int b, double value) {
    const int e = HessEntry(a, b);
    if (static_cast<int>(hess_cost_.size()) <= e) hess_cost_.resize(e + 1, 0.0);
    hess_cost_[e] += value;
  }
  void BuildHessianStructure() {
    const MpcWeights& q = s_.weights;
    // Dynamics (and lateral acceleration): dense over the reduced variables of each stage.
    hess_stage_.resize(N_ * D2::kHess);
    for (int k = 0; k < N_; ++k)
      for (int a = 0; a < kNr; ++a)
        for (int b = 0; b <= a; ++b)
          hess_stage_[k * D2::kHess + D2::Index(a, b)] = HessEntry(k * kL + ReducedLocal(a), k * kL + ReducedLocal(b));
    // Cost: diagonal state terms, input terms and the input-change coupling.
    hess_speed_.assign(along_road_ ? (N_ + 1) * kSpeedHess : 0, -1);
    for (int k = 0; k <= N_; ++k) {
      const double f = k < N_ ? 1.0 : q.terminal_factor;
      if (f == 0.0) continue;
      AddCost(StateIndex(k, 1), StateIndex(k, 1), 2.0 * f * q.lateral_offset);
      AddCost(StateIndex(k, kPsi), StateIndex(k, kPsi), 2.0 * f * q.heading);
      if (!along_road_) {
        AddCost(StateIndex(k, kSpeed), StateIndex(k, kSpeed), 2.0 * f * q.speed);
      } else {
        // (psi, v) block of the along-road speed term, filled at every evaluation.
        int* idx = &hess_speed_[k * kSpeedHess];
        idx[0] = HessEntry(StateIndex(k, kPsi), StateIndex(k, kPsi));
        idx[1] = HessEntry(StateIndex(k, kSpeed), StateIndex(k, kPsi));
        idx[2] = HessEntry(StateIndex(k, kSpeed), StateIndex(k, kSpeed));
      }
    }
    for (int k = 0; k < N_; ++k) {
      // u_k enters the change terms of k and k + 1 (k = 0: only if that term is penalised)
      const double nd = (k + 1 < N_ ? 1.0 : 0.0) + (k > 0 || q.penalise_first_input_change ? 1.0 : 0.0);
      const double nda = (k + 1 < N_ ? AccelChangeFactor(k + 1) : 0.0) + AccelChangeFactor(k);
      AddCost(InputIndex(k, kSteer), InputIndex(k, kSteer), 2.0 * q.steering + nd * 2.0 * q.steering_change);
      AddCost(InputIndex(k, kAccel), InputIndex(k, kAccel), 2.0 * q.accel + nda * 2.0 * q.accel_change);
      if (k > 0) {
        AddCost(InputIndex(k, kSteer), InputIndex(k - 1, kSteer), -2.0 * q.steering_change);
        AddCost(InputIndex(k, kAccel), InputIndex(k - 1, kAccel), -2.0 * q.accel_change);
      }
    }
    // Safety: (X, X), (Y, Y), (v, v), (X, v) at stage k; slack diagonal.
    hess_safe_.resize(4 * n_safety_);
    for (int k = 1; k <= N_; ++k)
      for (int o = 0; o < n_obs_; ++o) {
        const int j = SafetyIndex(k, o);
        hess_safe_[4 * j] = HessEntry(StateIndex(k, 0), StateIndex(k, 0));
        hess_safe_[4 * j + 1] = HessEntry(StateIndex(k, 1), StateIndex(k, 1));
        if (gipps_) {
          hess_safe_[4 * j + 2] = HessEntry(StateIndex(k, kSpeed), StateIndex(k, kSpeed));
          hess_safe_[4 * j + 3] = HessEntry(StateIndex(k, 0), StateIndex(k, kSpeed));
        }
        if (soft_) AddCost(SlackIndex(j), SlackIndex(j), 2.0 * s_.safety.quadratic_penalty);
      }
    hess_cost_.resize(hess_row_.size(), 0.0);
    hess_map_.clear();
  }

  /// The derivative pass relies on translation and rotation equivariance (EnsureDerivatives);
  /// checked here for the model and parameters at hand, at a generic state.
  void CheckPlanarEquivariance() const {
    State x = State::Zero();
    for (int i = kPsi + 1; i < kNx; ++i) x(i) = 0.3 * (i - kPsi);
    x(kSpeed) = 20.0;
    Input u;
    u << 0.05, 0.5;
    const State f0 = model_.template Derivative<double>(x, u);
    const double lat0 = Traits::template LateralAccel<double>(model_, x, u);
    const double psi = 0.7;
    x(0) = 123.0;
    x(1) = -7.0;
    x(kPsi) = psi;
    const State f1 = model_.template Derivative<double>(x, u);
    const double lat1 = Traits::template LateralAccel<double>(model_, x, u);
    const double c = std::cos(psi), sn = std::sin(psi);
    State rotated = f0;
    rotated(0) = c * f0(0) - sn * f0(1);
    rotated(1) = sn * f0(0) + c * f0(1);
    // Rounding of the trigonometric functions in the model: a few ulp of the largest rate.
    const double tol = 1e-12 * (1.0 + f0.cwiseAbs().maxCoeff());
    if ((rotated - f1).cwiseAbs().maxCoeff() > tol || std::abs(lat1 - lat0) > tol)
      throw std::logic_error("MpcProblem: the model is not translation and rotation equivariant "
                             "(its derivative must depend on X, Y and psi only through the rotation of the velocity)");
  }

  Model model_;
  MpcSettings s_;
  int N_;
  int n_obs_;
  bool rate_on_ = false, accel_rate_on_ = false, lat_on_ = false, soft_ = true, gipps_ = true;
  int p_ = 2;
  int n_safety_ = 0, n_base_ = 0, n_ = 0, m_ = 0;
  int row_dyn_ = 0, row_rate_ = 0, row_accel_rate_ = 0, row_lat_ = 0, row_safe_ = 0;

  double t0_ = 0.0;
  State x_init_;
  Eigen::Vector2d u_prev_ = Eigen::Vector2d::Zero();
  std::vector<MpcTarget> ref_;
  std::vector<ObstacleData> obstacles_;

  using DV = Dual2<kNr - 1>;
  using SV = typename Model::template State<DV>;
  using IV = typename Model::template Input<DV>;
  using StageKey = std::array<double, kNr - 1>;
  /// One stage's second-order pass, keyed by its speeds and inputs (EnsureDerivatives).
  struct StagePass {
    bool valid = false;
    StageKey key{};
    SV d;
    DV lat;
    bool Matches(const StageKey& k) const { return valid && std::memcmp(key.data(), k.data(), sizeof(StageKey)) == 0; }
  };
  std::vector<StagePass> passes_;
  long stage_passes_ = 0;

  bool values_valid_ = false, derivs_valid_ = false;
  bool derivs_with_values_ = false;      ///< this point's derivatives were made with its values (Constraints)
  bool derivs_asked_ = false;            ///< Ipopt asked for this point's derivatives
  bool derivs_with_values_next_ = true;  ///< make the next new point's derivatives with its values
  std::vector<State> phi_;
  std::vector<Eigen::Matrix<double, kNx, kNr>> phi_grad_;
  std::vector<Eigen::Matrix<double, D2::kHess, kNx>> phi_hess_;  // column i: packed Hessian of output i
  std::vector<double> lat_val_;
  std::vector<Eigen::Matrix<double, kNr, 1>> lat_grad_;
  std::vector<Eigen::Matrix<double, D2::kHess, 1>> lat_hess_;

  std::vector<int> jac_row_, jac_col_;
  std::vector<int> hess_row_, hess_col_;
  std::map<std::pair<int, int>, int> hess_map_;
  std::vector<double> hess_cost_;
  static constexpr int kSpeedHess = 3;  ///< (psi,psi) (v,psi) (v,v)
  std::vector<int> hess_speed_;         ///< per stage k = 0..N, when along_road_
  bool along_road_ = false;             ///< weights.speed_along_road
  std::vector<int> hess_stage_;
  std::vector<int> hess_safe_;
};

}  // namespace safelane::control_internal
