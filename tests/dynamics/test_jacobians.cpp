#include <catch2/catch.hpp>
#include <random>

#include "safelane/dynamics/dynamic_bicycle.hpp"
#include "safelane/dynamics/jacobian.hpp"
#include "safelane/dynamics/kinematic_bicycle.hpp"
#include "safelane/dynamics/rk4.hpp"
#include "support/finite_difference.hpp"

using namespace safelane;
using test::CentralDifferenceJacobian;
using test::kCentralDifferenceTolerance;
using test::MaxScaledError;

namespace {

constexpr unsigned kSeed = 20261214;
constexpr int kPoints = 200;

template <typename Model>
double WorstJacobianError(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
  constexpr int nx = Model::kStates, nu = Model::kInputs;
  const Linearization<Model> lin = Linearize(model, typename Model::template State<double>(x),
                                             typename Model::template Input<double>(u));
  Eigen::VectorXd xu(nx + nu);
  // Element by element: GCC 12 warns falsely (-Wstringop-overread/-overflow) on the vectorised
  // block copies here.
  for (int i = 0; i < nx; ++i) xu(i) = x(i);
  for (int j = 0; j < nu; ++j) xu(nx + j) = u(j);
  const Eigen::MatrixXd numeric = CentralDifferenceJacobian(
      [&](const Eigen::VectorXd& z) -> Eigen::VectorXd {
        return model.template Derivative<double>(typename Model::template State<double>(z.head(nx)),
                                                 typename Model::template Input<double>(z.tail(nu)));
      },
      xu);
  Eigen::MatrixXd analytic(nx, nx + nu);
  analytic << lin.A, lin.B;
  return MaxScaledError(analytic, numeric);
}

// Random dynamic-bicycle states in the operating range: v_x from the blend band to 40 m/s.
Eigen::VectorXd RandomDynamicState(std::mt19937& rng) {
  std::uniform_real_distribution<double> pos(-50, 50), psi(-0.5, 0.5), vx(1.2, 40), vy(-1, 1), r(-0.5, 0.5);
  Eigen::VectorXd x(6);
  x << pos(rng), pos(rng), psi(rng), vx(rng), vy(rng), r(rng);
  return x;
}
Eigen::VectorXd RandomInput(std::mt19937& rng) {
  std::uniform_real_distribution<double> delta(-0.3, 0.3), a(-8, 3);
  Eigen::VectorXd u(2);
  u << delta(rng), a(rng);
  return u;
}

struct Rk4Discrete {
  static constexpr int kStates = 6, kInputs = 2;
  template <typename T> using State = DynamicBicycle::State<T>;
  template <typename T> using Input = DynamicBicycle::Input<T>;
  DynamicBicycle model;
  template <typename T>
  State<T> Derivative(const State<T>& x, const Input<T>& u) const { return Rk4Step<DynamicBicycle, T>(model, x, u, 0.1, 2); }
};

struct Broken {
  static constexpr int kStates = 4, kInputs = 2;
  template <typename T> using State = KinematicBicycle::State<T>;
  template <typename T> using Input = KinematicBicycle::Input<T>;
  KinematicBicycle model{1.156, 1.423};
  template <typename T>
  State<T> Derivative(const State<T>& x, const Input<T>& u) const {
    State<T> f = model.Derivative<T>(x, u);
    if constexpr (!std::is_same_v<T, double>) {
      f(3).derivatives() *= 2.0;  // wrong chain rule
    }
    return f;
  }
};

}  // namespace

TEST_CASE("kinematic bicycle: AutoDiff Jacobians match central differences", "[unit][dynamics][derivatives]") {
  const KinematicBicycle model(VehicleParameters::Bmw320i());
  std::mt19937 rng(kSeed);
  std::uniform_real_distribution<double> pos(-50, 50), psi(-3, 3), v(0, 40);
  for (int i = 0; i < kPoints; ++i) {
    Eigen::VectorXd x(4);
    x << pos(rng), pos(rng), psi(rng), v(rng);
    CHECK(WorstJacobianError(model, x, RandomInput(rng)) < kCentralDifferenceTolerance);
  }
}

TEST_CASE("dynamic bicycle: AutoDiff Jacobians match central differences for every tyre model",
          "[unit][dynamics][derivatives]") {
  for (TyreModel tyre : {TyreModel::kLinear, TyreModel::kFiala, TyreModel::kPacejka}) {
    DynamicBicycleOptions opt;
    opt.tyre_model = tyre;
    const DynamicBicycle model(VehicleParameters::Bmw320i(), opt);
    std::mt19937 rng(kSeed);
    double worst = 0.0;
    for (int i = 0; i < kPoints; ++i) worst = std::max(worst, WorstJacobianError(model, RandomDynamicState(rng), RandomInput(rng)));
    INFO(ToString(tyre) << ": worst scaled error " << worst);
    CHECK(worst < kCentralDifferenceTolerance);
  }
}

TEST_CASE("RK4 step: AutoDiff Jacobian matches central differences", "[unit][dynamics][derivatives]") {
  // A discrete model built from the continuous one: x+ = RK4(x, u), differentiated through.
  const Rk4Discrete discrete;
  std::mt19937 rng(kSeed + 1);
  for (int i = 0; i < 50; ++i) CHECK(WorstJacobianError(discrete, RandomDynamicState(rng), RandomInput(rng)) < kCentralDifferenceTolerance);
}

TEST_CASE("the derivative check fails on a deliberately wrong derivative", "[unit][dynamics][derivatives]") {
  // A model whose value is the kinematic bicycle's, but whose AutoDiff derivative of v' with
  // respect to the acceleration input is doubled: the check must see it.
  const Broken broken;
  std::mt19937 rng(kSeed);
  Eigen::VectorXd x(4);
  x << 1.0, 2.0, 0.1, 15.0;
  CHECK(WorstJacobianError(broken, x, RandomInput(rng)) > 0.5);
}
