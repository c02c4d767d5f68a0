// Exact derivatives of the MPC's NLP (no Ipopt): the second-order dual scalar against closed
// forms, and the constraint Jacobian, objective gradient and Hessian of the Lagrangian against
// central differences, for both models and every constraint kind; each check is also shown to
// fail on a deliberately wrong derivative.
#include <catch2/catch.hpp>
#include <random>

#include "control/dual2.hpp"
#include "control/mpc_problem.hpp"
#include "control/nmpc_problems.hpp"
#include "safelane/control/reference.hpp"
#include "support/finite_difference.hpp"

using namespace safelane;
using control_internal::Dual2;
using control_internal::MpcProblem;
using test::CentralStep;
using test::kCentralDifferenceTolerance;

namespace {

constexpr unsigned kSeed = 20261214;
// Closed-form dual results agree to rounding: a few ulps of values of order 1-10.
constexpr double kRoundingTolerance = 1e-12;
// Hessian by central differences of the analytic gradient / Jacobian: same O(eps^(2/3))
// error as a first derivative check, scaled by the size of the third derivatives of the RK4
// step of a stiff tyre model; 1e-5 relative keeps a margin of ~100 while any wrong term is O(1).
constexpr double kHessianTolerance = 1e-5;

template <typename Model>
struct Fixture {
  MpcProblem<Model> p;
  std::vector<double> w;
  std::vector<double> lambda;
  /// heading_offset_rad turns every stage's heading by that much (the derivative pass treats
  /// the heading in closed form: exercise it far from 0).
  Fixture(const Model& model, const MpcSettings& s, const MpcScenario& sc, unsigned seed, double heading_offset_rad = 0.0)
      : p(model, s, static_cast<int>(sc.obstacles.size())) {
    ControlInput up;
    up.steering_rad = 0.01;
    up.accel_mps2 = 0.3;
    p.SetData(0.3, typename MpcProblem<Model>::State(sc.x_init), up, *sc.reference, sc.obstacles);
    w.assign(p.n(), 0.0);
    p.ColdStart(w.data());
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> pert(-1.0, 1.0);
    // Perturb inputs, positions and speeds so every term is exercised away from the roll-out.
    for (int k = 0; k < s.horizon_steps; ++k) {
      w[MpcProblem<Model>::InputIndex(k, 0)] = 0.05 * pert(rng);
      w[MpcProblem<Model>::InputIndex(k, 1)] = 1.0 * pert(rng);
    }
    for (int k = 0; k <= s.horizon_steps; ++k)
      for (int i = 0; i < Model::kStates; ++i) w[MpcProblem<Model>::StateIndex(k, i)] += (i < 2 ? 0.5 : 0.02) * pert(rng);
    for (int k = 0; k <= s.horizon_steps; ++k) w[MpcProblem<Model>::StateIndex(k, 2)] += heading_offset_rad;
    for (int j = 0; j < p.n_safety() && p.soft(); ++j) w[p.SlackIndex(j)] = 0.1 + 0.05 * pert(rng);
    lambda.resize(p.m());
    for (double& l : lambda) l = pert(rng);
  }
  Eigen::VectorXd G(const std::vector<double>& x) {
    Eigen::VectorXd g(p.m());
    p.Invalidate();
    p.Constraints(x.data(), g.data());
    return g;
  }
  Eigen::MatrixXd DenseJacobian(const std::vector<double>& x) {
    std::vector<int> r(p.nnz_jac()), c(p.nnz_jac());
    std::vector<double> v(p.nnz_jac());
    p.JacobianStructure(r.data(), c.data());
    p.Invalidate();
    p.Jacobian(x.data(), v.data());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(p.m(), p.n());
    for (int e = 0; e < p.nnz_jac(); ++e) J(r[e], c[e]) += v[e];
    return J;
  }
  Eigen::VectorXd GradL(const std::vector<double>& x, double sigma) {
    std::vector<double> gf(p.n());
    p.Gradient(x.data(), gf.data());
    Eigen::VectorXd l = Eigen::Map<Eigen::VectorXd>(lambda.data(), p.m());
    return sigma * Eigen::Map<Eigen::VectorXd>(gf.data(), p.n()) + DenseJacobian(x).transpose() * l;
  }
  Eigen::MatrixXd DenseHessian(const std::vector<double>& x, double sigma, double corrupt = 1.0) {
    std::vector<int> r(p.nnz_hess()), c(p.nnz_hess());
    std::vector<double> v(p.nnz_hess());
    p.HessianStructure(r.data(), c.data());
    p.Invalidate();
    p.Hessian(x.data(), sigma, lambda.data(), v.data());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(p.n(), p.n());
    for (int e = 0; e < p.nnz_hess(); ++e) {
      REQUIRE(r[e] >= c[e]);  // lower triangle only
      H(r[e], c[e]) += corrupt * v[e];
      if (r[e] != c[e]) H(c[e], r[e]) += corrupt * v[e];
    }
    return H;
  }

  double JacobianError(double corrupt = 1.0) {
    const Eigen::MatrixXd J = corrupt * DenseJacobian(w);
    Eigen::MatrixXd N(p.m(), p.n());
    for (int j = 0; j < p.n(); ++j) {
      const double h = CentralStep(w[j]);
      std::vector<double> wp = w, wm = w;
      wp[j] += h;
      wm[j] -= h;
      N.col(j) = (G(wp) - G(wm)) / (2.0 * h);
    }
    return test::MaxScaledError(J, N);
  }
  double GradientError() {
    std::vector<double> gf(p.n());
    p.Gradient(w.data(), gf.data());
    double worst = 0.0;
    for (int j = 0; j < p.n(); ++j) {
      const double h = CentralStep(w[j]);
      std::vector<double> wp = w, wm = w;
      wp[j] += h;
      wm[j] -= h;
      const double num = (p.Objective(wp.data()) - p.Objective(wm.data())) / (2.0 * h);
      worst = std::max(worst, std::abs(gf[j] - num) / std::max(1.0, std::abs(num)));
    }
    return worst;
  }
  double HessianError(double corrupt = 1.0) {
    const double sigma = 0.7;
    const Eigen::MatrixXd H = DenseHessian(w, sigma, corrupt);
    Eigen::MatrixXd N(p.n(), p.n());
    for (int j = 0; j < p.n(); ++j) {
      const double h = CentralStep(w[j]);
      std::vector<double> wp = w, wm = w;
      wp[j] += h;
      wm[j] -= h;
      N.col(j) = (GradL(wp, sigma) - GradL(wm, sigma)) / (2.0 * h);
    }
    return test::MaxScaledError(H, N);
  }
};

MpcSettings AllConstraintsOn(MpcSettings s, int horizon) {
  s.horizon_steps = horizon;
  s.max_steering_rate_radps = 0.4;
  s.max_accel_rate_mps3 = 10.0;
  s.weights.first_accel_change_factor = 4.0;  // the k = 0 change term weighted apart
  s.max_lateral_accel_mps2 = 4.0;
  s.weights.terminal_factor = 1.0;
  return s;
}

}  // namespace

TEST_CASE("Dual2 matches closed-form first and second derivatives", "[unit][control][derivatives]") {
  using D = Dual2<2>;
  const double a = 0.3, b = 1.7;
  const D x = D::Variable(a, 0), y = D::Variable(b, 1);
  const D f = sin(x) * y * y + atan2(x, D(1.0)) / y - tan(x * 0.5) + sqrt(y) * exp(x);
  // f = sin(a) b^2 + atan(a)/b - tan(a/2) + sqrt(b) e^a
  const double fa = std::cos(a) * b * b + 1.0 / (1.0 + a * a) / b - 0.5 / Square(std::cos(0.5 * a)) + std::sqrt(b) * std::exp(a);
  const double fb = 2.0 * std::sin(a) * b - std::atan(a) / (b * b) + 0.5 / std::sqrt(b) * std::exp(a);
  const double faa = -std::sin(a) * b * b - 2.0 * a / Square(1.0 + a * a) / b -
                     0.5 * std::tan(0.5 * a) / Square(std::cos(0.5 * a)) + std::sqrt(b) * std::exp(a);
  const double fab = 2.0 * std::cos(a) * b - 1.0 / (1.0 + a * a) / (b * b) + 0.5 / std::sqrt(b) * std::exp(a);
  const double fbb = 2.0 * std::sin(a) + 2.0 * std::atan(a) / (b * b * b) - 0.25 / (b * std::sqrt(b)) * std::exp(a);
  CHECK(f.g[0] == Approx(fa).epsilon(kRoundingTolerance));
  CHECK(f.g[1] == Approx(fb).epsilon(kRoundingTolerance));
  CHECK(f.Hessian(0, 0) == Approx(faa).epsilon(kRoundingTolerance));
  CHECK(f.Hessian(1, 0) == Approx(fab).epsilon(kRoundingTolerance));
  CHECK(f.Hessian(0, 1) == Approx(fab).epsilon(kRoundingTolerance));
  CHECK(f.Hessian(1, 1) == Approx(fbb).epsilon(kRoundingTolerance));
}

TEST_CASE("the dynamic bicycle skips the rotation at a constant heading 0 with the same result bit for bit", "[unit][control][derivatives]") {
  using D = Dual2<5>;
  const DynamicBicycle model(VehicleParameters::Bmw320i(), DynamicBicycleOptions());
  DynamicBicycle::State<D> x;
  DynamicBicycle::Input<D> u;
  x(DynamicBicycle::kX) = D(0.0);
  x(DynamicBicycle::kY) = D(0.0);
  x(DynamicBicycle::kPsi) = D(0.0);  // as the MPC's derivative pass starts every step
  x(DynamicBicycle::kVx) = D::Variable(22.0, 0);
  x(DynamicBicycle::kVy) = D::Variable(0.4, 1);
  x(DynamicBicycle::kR) = D::Variable(0.05, 2);
  u(DynamicBicycle::kSteering) = D::Variable(0.02, 3);
  u(DynamicBicycle::kAccel) = D::Variable(-1.0, 4);
  CHECK(IsConstantZero(x(DynamicBicycle::kPsi)));
  CHECK(!IsConstantZero(x(DynamicBicycle::kVx)));
  CHECK(!IsConstantZero(D::Variable(0.0, 2)));  // value 0 but a variable
  const auto dx = model.Derivative(x, u);
  const D& psi = x(DynamicBicycle::kPsi);
  const D& vx = x(DynamicBicycle::kVx);
  const D& vy = x(DynamicBicycle::kVy);
  const D rotated_x = vx * cos(psi) - vy * sin(psi), rotated_y = vx * sin(psi) + vy * cos(psi);
  CHECK(dx(DynamicBicycle::kX).v == rotated_x.v);
  CHECK(dx(DynamicBicycle::kY).v == rotated_y.v);
  for (int i = 0; i < 5; ++i) {
    CHECK(dx(DynamicBicycle::kX).g[i] == rotated_x.g[i]);
    CHECK(dx(DynamicBicycle::kY).g[i] == rotated_y.g[i]);
  }
  for (int i = 0; i < D::kHess; ++i) {
    CHECK(dx(DynamicBicycle::kX).h[i] == rotated_x.h[i]);
    CHECK(dx(DynamicBicycle::kY).h[i] == rotated_y.h[i]);
  }
}

TEST_CASE("the Magic Formula and Atan in one chain-rule step equal their elementary steps on Dual2", "[unit][control][derivatives]") {
  // The closed-form F, F', F'' of MagicFormulaWithDerivatives, applied by Dual2 in one step,
  // against the formula evaluated operation by operation on Dual2 (the path double and
  // AutoDiff take), for two variables entering the slip angle nonlinearly, before, at and
  // beyond the force peak (about 0.08 rad for the BMW 320i's tyres).
  const TyreParameters tyre = VehicleParameters::Bmw320i().front_tyre;
  const double load_N = 5000.0;
  using D = Dual2<2>;
  for (double a0 : {-0.3, -0.05, 0.0, 0.02, 0.08, 0.15, 0.6}) {
    const D x = D::Variable(a0, 0), y = D::Variable(0.7, 1);
    const D alpha = x + 0.1 * x * y - 0.07;  // alpha = a0 + 0.07 a0 - 0.07 at y = 0.7
    const D fast = LateralTyreForce(TyreModel::kPacejka, alpha, load_N, tyre);
    const D ba = tyre.B * alpha;
    const D slow = tyre.D * load_N * sin(tyre.C * atan2(D(ba - tyre.E * (ba - atan2(ba, D(1.0)))), D(1.0)));
    INFO("alpha = " << alpha.v);
    CHECK(fast.v == Approx(slow.v).epsilon(kRoundingTolerance).margin(1e-9));
    for (int i = 0; i < 2; ++i) CHECK(fast.g[i] == Approx(slow.g[i]).epsilon(kRoundingTolerance).margin(1e-7));
    for (int t = 0; t < D::kHess; ++t) CHECK(fast.h[t] == Approx(slow.h[t]).epsilon(kRoundingTolerance).margin(1e-5));
    // The value is the double path's, bit for bit up to rounding.
    CHECK(fast.v == Approx(LateralTyreForce(TyreModel::kPacejka, alpha.v, load_N, tyre)).epsilon(kRoundingTolerance));
    // Atan (the slip angles) takes the one-step path too: equal to atan2(., 1) step by step.
    const D at = Atan(alpha), at2 = atan2(alpha, D(1.0));
    CHECK(at.v == Approx(at2.v).epsilon(kRoundingTolerance).margin(1e-15));
    for (int i = 0; i < 2; ++i) CHECK(at.g[i] == Approx(at2.g[i]).epsilon(kRoundingTolerance).margin(1e-15));
    for (int t = 0; t < D::kHess; ++t) CHECK(at.h[t] == Approx(at2.h[t]).epsilon(kRoundingTolerance).margin(1e-15));
  }
}

TEST_CASE("MPC NLP derivatives match central differences (kinematic, reference problem)", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcReferenceScenario();
  Fixture<KinematicBicycle> f(sc.kinematic, [&] { MpcSettings s = sc.settings; s.horizon_steps = 8; return s; }(), sc, kSeed);
  CHECK(f.GradientError() < kCentralDifferenceTolerance);
  CHECK(f.JacobianError() < kCentralDifferenceTolerance);
  CHECK(f.HessianError() < kHessianTolerance);
}

TEST_CASE("MPC NLP derivatives match central differences (kinematic, Gipps soft, all constraints)", "[unit][control][derivatives]") {
  MpcScenario sc = NmpcReferenceScenario();
  MpcSettings s = AllConstraintsOn(MpcSettings::DynamicDefault(-5.625, 5.625), 8);
  Fixture<KinematicBicycle> f(sc.kinematic, s, sc, kSeed + 1);
  REQUIRE(f.p.soft());
  CHECK(f.GradientError() < kCentralDifferenceTolerance);
  CHECK(f.JacobianError() < kCentralDifferenceTolerance);
  CHECK(f.HessianError() < kHessianTolerance);
}

TEST_CASE("MPC NLP derivatives match central differences (dynamic bicycle, default problem)", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcDefaultScenario();
  for (const TyreModel tyre : {TyreModel::kPacejka, TyreModel::kLinear, TyreModel::kFiala}) {
    DynamicBicycleOptions opt;
    opt.tyre_model = tyre;
    const DynamicBicycle model(VehicleParameters::Bmw320i(), opt);
    MpcSettings s = AllConstraintsOn(sc.settings, 6);
    s.rk4_substeps = 2;
    Fixture<DynamicBicycle> f(model, s, sc, kSeed + 2);
    INFO("tyre model " << ToString(tyre));
    CHECK(f.GradientError() < kCentralDifferenceTolerance);
    CHECK(f.JacobianError() < kCentralDifferenceTolerance);
    CHECK(f.HessianError() < kHessianTolerance);
  }
}

TEST_CASE("MPC NLP derivatives match central differences far from heading 0", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcDefaultScenario();
  for (const double heading : {0.9, -2.5}) {
    INFO("heading offset " << heading << " rad");
    MpcSettings s = AllConstraintsOn(sc.settings, 5);
    Fixture<DynamicBicycle> fd(sc.dynamic, s, sc, kSeed + 4, heading);
    CHECK(fd.JacobianError() < kCentralDifferenceTolerance);
    CHECK(fd.HessianError() < kHessianTolerance);
    const MpcScenario ref = NmpcReferenceScenario();
    Fixture<KinematicBicycle> fk(ref.kinematic, AllConstraintsOn(MpcSettings::DynamicDefault(-5.625, 5.625), 5), ref,
                                 kSeed + 5, heading);
    CHECK(fk.JacobianError() < kCentralDifferenceTolerance);
    CHECK(fk.HessianError() < kHessianTolerance);
  }
}

TEST_CASE("the derivative checks fail on deliberately wrong derivatives", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcDefaultScenario();
  Fixture<DynamicBicycle> f(sc.dynamic, AllConstraintsOn(sc.settings, 4), sc, kSeed + 3);
  // A Jacobian or Hessian off by 1 % everywhere is caught by a wide margin.
  CHECK(f.JacobianError(1.01) > 10.0 * kCentralDifferenceTolerance);
  CHECK(f.HessianError(1.01) > 10.0 * kHessianTolerance);
}

TEST_CASE("MPC NLP structure: sizes of the reference problem", "[unit][control]") {
  const MpcScenario sc = NmpcReferenceScenario();
  MpcProblem<KinematicBicycle> p(sc.kinematic, sc.settings, 3);
  // NMPC-BENCHMARK.md: 244 variables, 284 constraints (4 + 160 + 120).
  CHECK(p.n() == 244);
  CHECK(p.m() == 284);
  // Hessian: 40 dense 4x4 reduced blocks (10 each), Y_k diagonals (40), input-change coupling
  // (2 x 39), safety X-X and Y-Y at stages 1..40 (X: 40 new, Y_40: 1 new).
  CHECK(p.nnz_hess() == 40 * 10 + 40 + 78 + 40 + 1);
}

TEST_CASE("references: constant lane, tabulated and the cubic lane change", "[unit][control]") {
  const ConstantLaneReference c(3.75, 25.0);
  CHECK(c.Sample(7.0).y_m == 3.75);
  CHECK(c.Sample(7.0).heading_rad == 0.0);
  const TabulatedReference t({{0.0, {0.0, 0.0, 20.0}}, {2.0, {2.0, 0.1, 22.0}}});
  CHECK(t.Sample(1.0).y_m == Approx(1.0));
  CHECK(t.Sample(1.0).speed_mps == Approx(21.0));
  CHECK(t.Sample(5.0).y_m == 2.0);
  CHECK_THROWS_AS(TabulatedReference({{1.0, {}}, {1.0, {}}}), std::invalid_argument);
  // Cubic path (METHODS.md sec. 4): y(0) = y0, y(s_f) = y_f, zero end slopes for theta = 0.
  const CubicLaneChangeReference l(1.0, 0.0, 3.75, 100.0, 25.0);
  CHECK(l.Sample(1.0).y_m == Approx(0.0).margin(1e-12));
  CHECK(l.Sample(5.0).y_m == Approx(3.75));
  CHECK(l.Sample(3.0).y_m == Approx(1.875));  // symmetric: halfway at half the length
  CHECK(l.Sample(3.0).heading_rad == Approx(std::atan(1.5 * 3.75 / 100.0)));  // max slope 3 dy / (2 s_f)
  CHECK(l.Sample(9.0).heading_rad == 0.0);
}

TEST_CASE("MPC settings validation names the field", "[unit][control]") {
  MpcSettings s;
  s.horizon_steps = 1;
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.horizon_steps"));
  s = MpcSettings();
  s.min_accel_mps2 = 3.0;
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.min_accel_mps2"));
  s = MpcSettings();
  s.safety.lateral_exponent = 3;
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.safety.lateral_exponent"));
  s = MpcSettings();
  s.ipopt.mu_strategy = "fast";
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.ipopt.mu_strategy"));
  s = MpcSettings();
  s.max_shifted_plan_fallbacks = -1;
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.max_shifted_plan_fallbacks"));
  s = MpcSettings();
  s.ipopt.warm_start_slack_bound_frac = 0.6;  // Ipopt's range ends at 0.5
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.ipopt.warm_start_slack_bound_frac"));
  s = MpcSettings();
  s.ipopt.warm_start_slack_bound_push = 0.0;
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.ipopt.warm_start_slack_bound_push"));
  s = MpcSettings();
  s.ipopt.primal_mu_max = 0.5 * s.ipopt.mu_init;  // below where the barrier starts
  CHECK_THROWS_WITH(s.Validate(), Catch::Contains("mpc.ipopt.primal_mu_max"));
  CHECK_NOTHROW(MpcSettings::ReferenceProblem().Validate());
  CHECK_NOTHROW(MpcSettings::DynamicDefault(-5.625, 5.625).Validate());
}

TEST_CASE("warm start: the previous solution shifted by one stage", "[unit][control]") {
  // Hard constraints (no slacks): the shift must not read past the last variable (ASan run).
  const MpcScenario sc = NmpcReferenceScenario();
  MpcProblem<KinematicBicycle> p(sc.kinematic, sc.settings, 3);
  p.SetData(0.0, MpcProblem<KinematicBicycle>::State(sc.x_init), ControlInput{}, *sc.reference, sc.obstacles);
  std::vector<double> prev(p.n()), w(p.n());
  for (int i = 0; i < p.n(); ++i) prev[i] = 0.001 * i;
  p.ShiftedStart(prev.data(), w.data());
  using P = MpcProblem<KinematicBicycle>;
  const int N = sc.settings.horizon_steps;
  for (int i = 0; i < 4; ++i) CHECK(w[P::StateIndex(0, i)] == sc.x_init(i));
  for (int k = 1; k < N; ++k)
    for (int i = 0; i < 4; ++i) CHECK(w[P::StateIndex(k, i)] == prev[P::StateIndex(k + 1, i)]);
  for (int k = 0; k + 1 < N; ++k)
    for (int j = 0; j < 2; ++j) CHECK(w[P::InputIndex(k, j)] == prev[P::InputIndex(k + 1, j)]);
  for (int j = 0; j < 2; ++j) CHECK(w[P::InputIndex(N - 1, j)] == prev[P::InputIndex(N - 1, j)]);
  KinematicBicycle::State<double> xl;
  for (int i = 0; i < 4; ++i) xl(i) = w[P::StateIndex(N - 1, i)];
  const KinematicBicycle::Input<double> ul(w[P::InputIndex(N - 1, 0)], w[P::InputIndex(N - 1, 1)]);
  const auto xn = Rk4Step<KinematicBicycle, double>(sc.kinematic, xl, ul, sc.settings.step_s);
  for (int i = 0; i < 4; ++i) CHECK(w[P::StateIndex(N, i)] == xn(i));
}

TEST_CASE("the reference-tracking start steers toward a lateral reference the shifted plan does not drive", "[unit][control]") {
  // A lane change that starts now: the reference is a lane to the left, the previous plan kept
  // the old lane (zero steering, gentle braking).
  const MpcScenario sc = NmpcDefaultScenario();
  using P = MpcProblem<DynamicBicycle>;
  const MpcSettings& s = sc.settings;
  const int N = s.horizon_steps;
  P p(sc.dynamic, s, static_cast<int>(sc.obstacles.size()));
  constexpr double kLaneWidth_m = 3.75;
  const double y0_m = sc.x_init(1);
  const ConstantLaneReference left(y0_m + kLaneWidth_m, 25.0);
  p.SetData(0.0, P::State(sc.x_init), ControlInput{}, left, sc.obstacles);
  std::vector<double> prev(p.n()), w(p.n());
  p.ColdStart(prev.data());
  for (int k = 0; k < N; ++k) prev[P::InputIndex(k, 1)] = -0.5;
  p.TrackingStart(prev.data(), w.data());
  // The accelerations are the shifted plan's.
  for (int k = 0; k < N; ++k) CHECK(w[P::InputIndex(k, 1)] == prev[P::InputIndex(std::min(k + 1, N - 1), 1)]);
  // The steering within its bound and rate, starting from u_prev's.
  double last = 0.0;
  for (int k = 0; k < N; ++k) {
    const double d = w[P::InputIndex(k, 0)];
    CHECK(std::abs(d) <= s.max_steering_rad);
    CHECK(std::abs(d - last) <= s.max_steering_rate_radps * s.step_s + 1e-12);
    last = d;
  }
  // The states are the rollout of these inputs: the dynamics rows hold exactly.
  for (int k = 0; k < N; ++k) {
    DynamicBicycle::State<double> x;
    for (int i = 0; i < DynamicBicycle::kStates; ++i) x(i) = w[P::StateIndex(k, i)];
    const DynamicBicycle::Input<double> u(w[P::InputIndex(k, 0)], w[P::InputIndex(k, 1)]);
    const auto next = Rk4Step<DynamicBicycle, double>(sc.dynamic, x, u, s.step_s, s.rk4_substeps);
    for (int i = 0; i < DynamicBicycle::kStates; ++i) CHECK(w[P::StateIndex(k + 1, i)] == next(i));
  }
  // It steers left first and ends nearer the new lane than it started (a wrong sign or a law
  // that does not steer fails here), without overshooting it by more than a tenth of a lane.
  CHECK(w[P::InputIndex(0, 0)] > 0.0);
  const double y_end_m = w[P::StateIndex(N, 1)];
  CHECK(y_end_m - y0_m > 0.5 * kLaneWidth_m);
  CHECK(y_end_m - y0_m < 1.1 * kLaneWidth_m);
}

TEST_CASE("stage passes are reused only where a stage's speeds and inputs are unchanged", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcDefaultScenario();
  const MpcSettings s = AllConstraintsOn(sc.settings, 6);
  Fixture<DynamicBicycle> f(sc.dynamic, s, sc, kSeed + 6);
  using P = MpcProblem<DynamicBicycle>;
  const int N = s.horizon_steps;
  // The reference: a problem that has never seen any other point.
  auto fresh = [&](const std::vector<double>& w) {
    Fixture<DynamicBicycle> g(sc.dynamic, s, sc, kSeed + 6);
    return std::make_pair(g.DenseJacobian(w), g.DenseHessian(w, 0.7));
  };
  const std::vector<double> w1 = f.w;
  f.DenseJacobian(w1);
  const long after_first = f.p.stage_passes();
  CHECK(after_first == N);

  SECTION("a point that differs only in positions, headings and slacks reuses every pass, exactly") {
    std::vector<double> w2 = w1;
    for (int k = 0; k <= N; ++k) {
      w2[P::StateIndex(k, 0)] += 3.0;
      w2[P::StateIndex(k, 2)] += 0.4;
    }
    for (int j = 0; j < f.p.n_safety(); ++j) w2[f.p.SlackIndex(j)] += 0.01;
    const Eigen::MatrixXd J = f.DenseJacobian(w2), H = f.DenseHessian(w2, 0.7);
    CHECK(f.p.stage_passes() == after_first);
    const auto [Jf, Hf] = fresh(w2);
    CHECK((J - Jf).cwiseAbs().maxCoeff() == 0.0);
    CHECK((H - Hf).cwiseAbs().maxCoeff() == 0.0);
  }
  SECTION("a changed speed or input recomputes that stage") {
    std::vector<double> w2 = w1;
    w2[P::StateIndex(2, DynamicBicycle::kVy)] += 1e-9;
    w2[P::InputIndex(4, 1)] += 0.1;
    const Eigen::MatrixXd H = f.DenseHessian(w2, 0.7);
    CHECK(f.p.stage_passes() == after_first + 2);
    CHECK((H - fresh(w2).second).cwiseAbs().maxCoeff() == 0.0);
  }
  SECTION("the shifted start reuses stage k + 1 for stage k") {
    std::vector<double> w2(f.p.n());
    f.p.ShiftedStart(w1.data(), w2.data());
    const Eigen::MatrixXd J = f.DenseJacobian(w2);
    // Stage 0 gets x_init's speeds; stages 1 .. N - 2 are the old 2 .. N - 1; stage N - 1 is the
    // old state N (never a stage) with the last input repeated.
    CHECK(f.p.stage_passes() == after_first + 2);
    CHECK((J - fresh(w2).first).cwiseAbs().maxCoeff() == 0.0);
  }
}

TEST_CASE("constraint values come with the derivatives while trial points are accepted, alone after a rejection or a backtracking iteration", "[unit][control][derivatives]") {
  const MpcScenario sc = NmpcDefaultScenario();
  const MpcSettings s = AllConstraintsOn(sc.settings, 6);
  Fixture<DynamicBicycle> f(sc.dynamic, s, sc, kSeed + 7);
  using P = MpcProblem<DynamicBicycle>;
  const int N = s.horizon_steps;
  std::vector<double> trial = f.w;
  for (int k = 0; k < N; ++k) trial[P::InputIndex(k, 1)] += 0.05;
  std::vector<double> g_with(f.p.m()), g_alone(f.p.m());
  // A new problem expects its points to be accepted: the values come from the second-order pass.
  f.p.Invalidate();
  f.p.Constraints(f.w.data(), g_with.data());
  CHECK(f.p.stage_passes() == N);
  // That point was never differentiated (a rejected trial): the next values come alone...
  f.p.Invalidate();
  f.p.Constraints(trial.data(), g_alone.data());
  CHECK(f.p.stage_passes() == N);
  f.p.Invalidate();
  f.p.Constraints(f.w.data(), g_alone.data());
  CHECK(f.p.stage_passes() == N);
  // ... and equal those of the second-order pass to rounding (positions of ~100 m: a few ulps).
  const double scale = Eigen::Map<Eigen::VectorXd>(g_with.data(), f.p.m()).cwiseAbs().maxCoeff();
  const Eigen::VectorXd diff = Eigen::Map<Eigen::VectorXd>(g_with.data(), f.p.m()) - Eigen::Map<Eigen::VectorXd>(g_alone.data(), f.p.m());
  CHECK(diff.cwiseAbs().maxCoeff() <= 1e-13 * std::max(1.0, scale));
  // Derivatives asked at a point valued alone (an accepted trial): from now on values and
  // derivatives come together again, and no extra pass is made for the derivatives themselves.
  std::vector<double> v(f.p.nnz_jac());
  f.p.Jacobian(f.w.data(), v.data());  // the same point: the cached passes of w serve
  const long before = f.p.stage_passes();
  f.p.Invalidate();
  f.p.Constraints(trial.data(), g_with.data());
  CHECK(f.p.stage_passes() == before + N);
  f.p.Jacobian(trial.data(), v.data());
  CHECK(f.p.stage_passes() == before + N);
  // Ipopt's intermediate callback reports an iteration that backtracked (two line-search
  // trials): the next first trial gets its values alone, even though the last point was
  // differentiated; one accepted at its first trial brings the values with the derivatives back.
  std::vector<double> trial2 = trial;
  for (int k = 0; k < N; ++k) trial2[P::InputIndex(k, 0)] += 0.001;
  f.p.NoteLineSearchTrials(2);
  f.p.Invalidate();
  f.p.Constraints(trial2.data(), g_alone.data());
  CHECK(f.p.stage_passes() == before + N);
  f.p.Jacobian(trial2.data(), v.data());  // accepted after all: its passes now
  CHECK(f.p.stage_passes() == before + 2 * N);
  f.p.NoteLineSearchTrials(1);
  f.p.Invalidate();
  f.p.Constraints(f.w.data(), g_with.data());
  CHECK(f.p.stage_passes() == before + 3 * N);
}

TEST_CASE("keep-out: the lateral term is dropped only where the Y bounds keep the ego from getting beside", "[unit][control]") {
  // Default scenario: a truck ahead in lane 2 (y = 0), two cars in lane 3 (y = 3.75). Confined
  // to lane 2 (|Y| <= 1.15) the ego can never be beside the truck (b = 0.9 + 1.275 + 0.3 m),
  // but it can be beside the lane-3 cars.
  const MpcScenario sc = NmpcDefaultScenario();
  using P = MpcProblem<DynamicBicycle>;
  for (const bool keep_behind : {true, false}) {
    MpcSettings s = sc.settings;
    s.min_y_m = -1.15;
    s.max_y_m = 1.15;
    s.safety.keep_behind_when_beside_unreachable = keep_behind;
    P p(sc.dynamic, s, static_cast<int>(sc.obstacles.size()));
    p.SetData(0.0, P::State(sc.x_init), ControlInput{}, *sc.reference, sc.obstacles);
    std::vector<double> w(p.n(), 0.0);
    p.ColdStart(w.data());
    const int k = 10;
    std::vector<double> moved = w;
    moved[P::StateIndex(k, 1)] += 0.8;  // slide toward the left bound
    INFO("keep_behind_when_beside_unreachable = " << keep_behind);
    // The truck: its keep-out value depends on Y only without the option.
    CHECK((p.SafetyValue(moved.data(), k, 0) == p.SafetyValue(w.data(), k, 0)) == keep_behind);
    // The lane-3 cars: always.
    CHECK(p.SafetyValue(moved.data(), k, 1) != p.SafetyValue(w.data(), k, 1));
  }
}

TEST_CASE("the speed term tracks the speed along the road when asked", "[unit][control]") {
  // Zero weights but the speed's: J = w_v sum_k (u_k - v_ref)^2 with u = v_x cos psi.
  const MpcScenario sc = NmpcDefaultScenario();
  using P = MpcProblem<DynamicBicycle>;
  const ConstantLaneReference ref(0.0, 30.0);
  for (const bool along_road : {true, false}) {
    MpcSettings s = sc.settings;
    s.horizon_steps = 4;
    s.weights = MpcWeights{};
    s.weights.lateral_offset = s.weights.heading = s.weights.steering = s.weights.accel = 0.0;
    s.weights.steering_change = s.weights.accel_change = 0.0;
    s.weights.terminal_factor = 1.0;
    s.weights.speed_along_road = along_road;
    s.safety.soft = false;
    P p(sc.dynamic, s, 0);
    p.SetData(0.0, P::State(sc.x_init), ControlInput{}, ref, {});
    std::vector<double> w(p.n(), 0.0);
    const double psi = 0.3, vx = 20.0;
    for (int k = 0; k <= s.horizon_steps; ++k) {
      w[P::StateIndex(k, DynamicBicycle::kPsi)] = psi;
      w[P::StateIndex(k, DynamicBicycle::kVx)] = vx;
    }
    const double u = along_road ? vx * std::cos(psi) : vx;
    INFO("along the road: " << along_road);
    CHECK(p.Objective(w.data()) == Approx(s.weights.speed * (s.horizon_steps + 1) * (u - 30.0) * (u - 30.0)).epsilon(1e-12));
  }
}

TEST_CASE("the keep-out's Gipps distance reaches its floor smoothly and never below the exact one", "[unit][control]") {
  // Follower ego behind a leader that drives 2 m/s faster: the exact distance is on its floor
  // below about 3.4 m/s of ego speed and grows above (a kink there, on which Ipopt cycled).
  const MpcScenario sc = NmpcDefaultScenario();
  using P = MpcProblem<DynamicBicycle>;
  MpcSettings s = sc.settings;
  const double eps = s.safety.gipps_floor_smoothing_m;
  REQUIRE(eps > 0.0);
  P p(sc.dynamic, s, 0);
  control_internal::ObstacleData d;
  d.length_m = 4.5;
  d.ego_follows = true;
  const double le = s.ego_geometry.length_m;
  double prev_slope = -1.0;
  for (double v = 0.0; v <= 8.0; v += 0.05) {
    const control_internal::ObstacleStage os{0.0, 0.0, v + 2.0, 1.0};
    const Dual2<1> a = p.SemiAxisX(v, d, os);
    const double exact = GippsSafeDistance(v, v + 2.0, le, d.length_m, s.safety.gipps);
    INFO("v = " << v);
    CHECK(a.v >= exact);
    CHECK(a.v <= exact + 0.5 * eps + 1e-12);
    CHECK(a.g[0] >= prev_slope - 1e-9);  // convex in v: the slope only grows
    // ... and without a jump: the exact max's slope jumps by about 1.5 (tau + v / b) at the kink.
    if (v > 0.0) CHECK(a.g[0] - prev_slope < 0.5);
    prev_slope = a.g[0];
  }
  // Far from the kink it approaches the exact distance: 0.5 (sqrt(x^2 + eps^2) - x) <= eps^2 / (4 x)
  // for x = exact - floor (12 m at 20 m/s: 0.02 m).
  const control_internal::ObstacleStage fast{0.0, 0.0, 20.0, 1.0};
  const double exact = GippsSafeDistance(20.0, 20.0, le, d.length_m, s.safety.gipps);
  const double x = exact - GippsSafeDistanceFloor(le, d.length_m, s.safety.gipps);
  REQUIRE(x > 5.0);
  const double excess = p.SemiAxisX(20.0, d, fast).v - exact;
  CHECK(excess > 0.0);
  CHECK(excess <= eps * eps / (4.0 * x));
}
