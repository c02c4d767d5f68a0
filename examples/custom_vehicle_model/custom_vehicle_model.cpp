// Adding a vehicle model (docs/extending.md): a kinematic single-track model whose steering and
// acceleration follow the commands with first-order lags (actuator dynamics),
//   X' = v cos psi,  Y' = v sin psi,  psi' = v tan(delta) / L,  v' = a,
//   delta' = (delta_cmd - delta) / T_delta,  a' = (a_cmd - a) / T_a,
// state x = [X, Y, psi, v, delta, a], input u = [delta_cmd, a_cmd]. Written once, templated on
// the scalar, it gets from the toolkit what the bicycle models get: RK4 steps (Rk4Step), CVODE
// integration (IntegrateModel) and exact Jacobians by automatic differentiation (Linearize),
// which this program checks against central differences.
//
// Prints the state after 3 s of a step steering command from RK4 and from CVODE and their
// difference, and the largest difference between the AutoDiff and the finite-difference
// Jacobians; exits 1 if either disagrees.
#include <Eigen/Core>
#include <cmath>
#include <cstdio>

#include "safelane/dynamics/cvode_integrator.hpp"
#include "safelane/dynamics/jacobian.hpp"
#include "safelane/dynamics/rk4.hpp"
#include "safelane/dynamics/vehicle_parameters.hpp"

namespace {

class LaggedKinematicBicycle {
 public:
  // What the toolkit's templates need: kStates, kInputs, State<T>, Input<T>, Derivative<T>.
  static constexpr int kStates = 6;
  static constexpr int kInputs = 2;
  template <typename T>
  using State = Eigen::Matrix<T, kStates, 1>;
  template <typename T>
  using Input = Eigen::Matrix<T, kInputs, 1>;

  LaggedKinematicBicycle(const safelane::VehicleParameters& p, double steering_lag_s, double accel_lag_s)
      : wheelbase_m_(p.wheelbase_m()), t_delta_(steering_lag_s), t_a_(accel_lag_s) {}

  template <typename T>
  State<T> Derivative(const State<T>& x, const Input<T>& u) const {
    using std::cos;
    using std::sin;
    using std::tan;
    State<T> dx;
    dx(0) = x(3) * cos(x(2));
    dx(1) = x(3) * sin(x(2));
    dx(2) = x(3) * tan(x(4)) / wheelbase_m_;
    dx(3) = x(5);
    dx(4) = (u(0) - x(4)) / t_delta_;
    dx(5) = (u(1) - x(5)) / t_a_;
    return dx;
  }

 private:
  double wheelbase_m_, t_delta_, t_a_;
};

}  // namespace

int main() {
  using namespace safelane;
  const LaggedKinematicBicycle model(VehicleParameters::Bmw320i(), 0.2, 0.3);
  using State = LaggedKinematicBicycle::State<double>;
  using Input = LaggedKinematicBicycle::Input<double>;
  const State x0 = (State() << 0, 0, 0, 25.0, 0, 0).finished();
  const Input u(0.02, -1.0);  // a small steering step and gentle braking

  // 3 s with RK4 at 10 ms, and with CVODE (BDF, tight tolerances).
  State x_rk4 = x0;
  for (int k = 0; k < 300; ++k) x_rk4 = Rk4Step<LaggedKinematicBicycle, double>(model, x_rk4, u, 0.01);
  State x_cvode = x0;
  const CvodeResult r = IntegrateModel(model, x_cvode, u, 3.0);
  const double diff = (x_rk4 - x_cvode).cwiseAbs().maxCoeff();
  std::printf("after 3 s: X %.3f m, Y %.3f m, psi %.4f rad, v %.3f m/s (RK4); CVODE differs by %.2e\n", x_rk4(0),
              x_rk4(1), x_rk4(2), x_rk4(3), diff);

  // Exact Jacobians (AutoDiff) against central differences at a generic point.
  const State x = (State() << 10, 1, 0.1, 20.0, 0.05, 0.5).finished();
  const auto lin = Linearize(model, x, u);
  const double h = 1e-6;  // central differences: error ~ h^2 f''' + eps / h, ~1e-9 here
  double worst = 0.0;
  for (int j = 0; j < 6; ++j) {
    State xp = x, xm = x;
    xp(j) += h;
    xm(j) -= h;
    const State col = (model.Derivative<double>(xp, u) - model.Derivative<double>(xm, u)) / (2 * h);
    worst = std::max(worst, (col - lin.A.col(j)).cwiseAbs().maxCoeff());
  }
  for (int j = 0; j < 2; ++j) {
    Input up = u, um = u;
    up(j) += h;
    um(j) -= h;
    const State col = (model.Derivative<double>(x, up) - model.Derivative<double>(x, um)) / (2 * h);
    worst = std::max(worst, (col - lin.B.col(j)).cwiseAbs().maxCoeff());
  }
  std::printf("largest |AutoDiff - central difference| over A and B: %.2e\n", worst);
  const double kIntegratorAgreement = 1e-5;  // RK4 at 10 ms (error ~1e-8) vs CVODE at rtol 1e-8
  const double kJacobianAgreement = 1e-6;    // the finite differences' own error, with margin
  if (!r.ok || diff > kIntegratorAgreement || worst > kJacobianAgreement) return 1;
  return 0;
}
